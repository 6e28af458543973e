steps: 0
wall_time_s: 3.3
steps_per_s: 188.2
sil_sample_ratio: 1.485
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_all seed=0 +sweep=evidence
  demos.root=/work/shared/atari_human_demo
