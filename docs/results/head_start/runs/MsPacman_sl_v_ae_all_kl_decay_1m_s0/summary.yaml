steps: 300160
wall_time_s: 1281.5
steps_per_s: 239.7
sil_sample_ratio: 2.218
command: python -m torchrl_saev.train +candidate=kl_decay_1m +sweep=head_start game=MsPacman
  +method=sl_v_ae_all pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: editing and git; collecting the Pong demonstrations-in-D run, its figures
  and tables at nice 19 (a few CPU-seconds, 12:00); a fresh machine, 11:56-12:19
