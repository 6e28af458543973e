steps: 1000000
wall_time_s: 1742.3
steps_per_s: 674.6
sil_sample_ratio: 1.451
command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=3
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing, git; at nice 19: two results-page commands and tests/test_results_page.py
  four times (54-111 s wall each, 04:43-04:58)'
