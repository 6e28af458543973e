steps: 1000000
wall_time_s: 1952.3
steps_per_s: 554.5
sil_sample_ratio: 1.663
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all_kl seed=4
  pretrain.checkpoint=MsPacman_sl_v_code_s1 transfer.probe.interval=10000 transfer.probe.updates=false
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing, git; at nice 19: two results-page commands and tests/test_results_page.py
  (121 s wall, 04:11-04:16)'
