steps: 1000000
wall_time_s: 5381.6
steps_per_s: 201.7
sil_sample_ratio: 1.454
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_all seed=0 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false pretrain.checkpoint=MsPacman_sl_v_ae_s0
beside: light editing, ruff and short nice-19 python scripts (config composition,
  about 5 min of one core at 16:47-17:02)
