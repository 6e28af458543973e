steps: 1000000
wall_time_s: 4197.2
steps_per_s: 268.4
sil_sample_ratio: 1.481
command: python -m torchrl_saev.train game=MsPacman +method=baseline seed=0 +sweep=evidence
  demos.root=/work/shared/atari_human_demo
beside: nothing noted
