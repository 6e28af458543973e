steps: 1000000
wall_time_s: 3129.2
steps_per_s: 369.9
sil_sample_ratio: 1.52
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_all seed=1 pretrain.checkpoint=MsPacman_sl_v_s0
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'at nice 19, 09:13-09:25: collecting MsPacman_sl_all_s1, the pages command
  (7 min wall)'
