steps: 1000000
wall_time_s: 4995.4
steps_per_s: 231.1
sil_sample_ratio: 1.467
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_all seed=0 +sweep=evidence
  demos.root=/work/shared/atari_human_demo
beside: short test runs of other work between 400k and 700k (20 min)
