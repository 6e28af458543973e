steps: 1000000
wall_time_s: 1813.6
steps_per_s: 654.4
sil_sample_ratio: 1.442
command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=2
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing, git; at nice 19: two results-page commands and tests/test_results_page.py
  (91 s wall, 03:40-03:55), and a mistaken start of the whole test suite killed after
  about a minute (03:57-03:59)'
