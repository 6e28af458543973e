steps: 1000000
wall_time_s: 2801.7
steps_per_s: 386.6
sil_sample_ratio: 1.739
command: python -m torchrl_saev.train game=MsPacman +method=sl_all seed=0 +sweep=evidence
  +candidate=kl_decay_500k transfer.probe.interval=10000 transfer.probe.updates=false
  pretrain.checkpoint=MsPacman_sl_s0 demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19 a few CPU-seconds: three report tests (7-19 s
  wall, 19:20-19:23), ruff'
