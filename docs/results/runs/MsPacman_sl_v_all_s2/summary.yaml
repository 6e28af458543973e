steps: 1000000
wall_time_s: 2962.9
steps_per_s: 376.1
sil_sample_ratio: 1.641
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_all seed=2 pretrain.checkpoint=MsPacman_sl_v_s0
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'at nice 19, 12:30-12:42: collecting the run before, the pages command (9
  min wall)'
