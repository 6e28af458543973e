steps: 1000000
wall_time_s: 3019.4
steps_per_s: 375.0
sil_sample_ratio: 1.487
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_all seed=1 pretrain.checkpoint=MsPacman_sl_v_ae_s0
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19 (06:21-06:37): collecting MsPacman_baseline_demos_s4,
  the pages command (5 min wall) and tests/test_results_page.py (4.5 min wall)'
