steps: 1000000
wall_time_s: 3217.3
steps_per_s: 361.9
sil_sample_ratio: 1.708
command: python -m torchrl_saev.train game=MsPacman +method=sl_all seed=0 +sweep=evidence
  pretrain.checkpoint=MsPacman_sl_s0 demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19 a few CPU-seconds: a pre-training''s row, two
  short test files (about 40 s of one core at 14:28) and --help checks'
