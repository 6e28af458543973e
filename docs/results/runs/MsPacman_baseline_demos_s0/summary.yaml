steps: 1000000
wall_time_s: 4338.0
steps_per_s: 320.4
sil_sample_ratio: 1.408
command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=0
  +sweep=evidence demos.root=/work/shared/atari_human_demo
beside: tests at nice 19 at 330k-440k; then paused (SIGSTOP) 11.5 min while tests
  ran
