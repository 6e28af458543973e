steps: 1000000
wall_time_s: 1784.6
steps_per_s: 677.3
sil_sample_ratio: 1.481
command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=1
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19 a few CPU-seconds: collecting the run before
  it, one pages regeneration and check (about 30 s), tests/test_results_page.py (80
  s at 01:55-01:57)'
