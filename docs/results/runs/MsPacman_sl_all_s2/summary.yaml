steps: 1000000
wall_time_s: 3112.6
steps_per_s: 362.5
sil_sample_ratio: 1.626
command: python -m torchrl_saev.train game=MsPacman +method=sl_all seed=2 pretrain.checkpoint=MsPacman_sl_s0
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: tail, sleep
