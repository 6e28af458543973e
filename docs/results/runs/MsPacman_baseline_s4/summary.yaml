steps: 1000000
wall_time_s: 1813.5
steps_per_s: 646.6
sil_sample_ratio: 1.418
command: python -m torchrl_saev.train game=MsPacman +method=baseline seed=4 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19 a few CPU-minutes: ruff, tests/test_intervals.py
  (35 s), one pages regeneration with its figures (about 15 s), duplicates (about
  1 min)'
