steps: 300160
wall_time_s: 1789.3
steps_per_s: 179.2
sil_sample_ratio: 1.586
command: python -m torchrl_saev.train +candidate=ms_floor_300k +sweep=head_start game=MsPacman
  +method=sl_v_ae_all pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: nothing but editing, git and ruff; kl_decay_1m's job ran 2.6 min before it
  (killed)
