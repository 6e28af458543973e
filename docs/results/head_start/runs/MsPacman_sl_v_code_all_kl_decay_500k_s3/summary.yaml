steps: 1000000
wall_time_s: 2080.5
steps_per_s: 523.0
sil_sample_ratio: 1.741
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all_kl seed=3
  pretrain.checkpoint=MsPacman_sl_v_code_s0 transfer.probe.interval=10000 transfer.probe.updates=false
  +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
beside: editing two reporting files (no tests run) and git; nice-19
