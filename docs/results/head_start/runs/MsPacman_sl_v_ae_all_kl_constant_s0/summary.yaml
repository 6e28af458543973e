steps: 300160
wall_time_s: 684.3
steps_per_s: 499.8
sil_sample_ratio: 1.867
command: python -m torchrl_saev.train +candidate=kl_constant +sweep=head_start game=MsPacman
  +method=sl_v_ae_all pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: 'editing and git; at nice 19: collecting the runs before it, the page''s tables
  and figures (about 20 CPU-s)'
