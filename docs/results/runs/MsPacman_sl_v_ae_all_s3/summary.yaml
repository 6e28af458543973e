steps: 1000000
wall_time_s: 2854.9
steps_per_s: 386.1
sil_sample_ratio: 1.608
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_all seed=3 pretrain.checkpoint=MsPacman_sl_v_ae_s0
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'at nice 19, 13:21-13:32: collecting the run before, the pages command'
