steps: 1000000
wall_time_s: 3006.8
steps_per_s: 382.0
sil_sample_ratio: 1.529
command: python -m torchrl_saev.train game=MsPacman +method=sl_all seed=1 pretrain.checkpoint=MsPacman_sl_s0
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: tail, top
