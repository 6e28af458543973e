steps: 1000000
wall_time_s: 2322.9
steps_per_s: 484.2
sil_sample_ratio: 1.515
command: python -m torchrl_saev.train game=MsPacman +method=baseline seed=1 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19 a few CPU-seconds: ruff, tests/test_user_cache.py
  (1 s), the import-graph check, the report drawing the beyond figure and the head-start
  table (about 10 CPU-s in all); the last seconds of tests/test_head_start_options.py
  (120 s, started during the pre-training before it) may have overlapped its start'
