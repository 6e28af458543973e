steps: 1000000
wall_time_s: 2792.2
steps_per_s: 413.3
sil_sample_ratio: 1.593
command: python -m torchrl_saev.train game=Pong +method=baseline_demos seed=0 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19, a few CPU-seconds each: collecting the [SL+V+AE]
  run, this page''s figures and tables (11:13-11:16); a fresh machine, 11:08-11:56'
