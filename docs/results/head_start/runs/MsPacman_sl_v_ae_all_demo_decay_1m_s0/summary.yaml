steps: 300160
wall_time_s: 1789.1
steps_per_s: 185.5
sil_sample_ratio: 1.288
command: python -m torchrl_saev.train +candidate=demo_decay_1m +sweep=head_start game=MsPacman
  +method=sl_v_ae_all pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: editing and git; at nice 19, a few CPU-seconds re-parsing two profiles' raw
  files in its first minutes and one 5-second pytest file
