steps: 1000000
wall_time_s: 2791.3
steps_per_s: 410.5
sil_sample_ratio: 1.562
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_all seed=2 pretrain.checkpoint=MsPacman_sl_v_ae_s0
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'at nice 19, 10:06-10:16: collecting MsPacman_sl_v_all_s1, the pages command'
