steps: 1000000
wall_time_s: 2971.5
steps_per_s: 392.4
sil_sample_ratio: 1.582
command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=4
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: editing, tail and top; nothing else on the cores
