steps: 1000000
wall_time_s: 2999.1
steps_per_s: 372.8
sil_sample_ratio: 1.757
command: python -m torchrl_saev.train game=MsPacman +method=sl_all +candidate=kl_500k_ms_floor_1m
  seed=1 +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false
  pretrain.checkpoint=MsPacman_sl_s1 demos.root=/work/shared/atari_human_demo demos.download=false
beside: editing and git; at nice 19 one --cfg job compose and pytest --collect-only
  (a few CPU-s, 01:45 and 02:02)
