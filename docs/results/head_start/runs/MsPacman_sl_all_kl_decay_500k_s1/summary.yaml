steps: 1000000
wall_time_s: 2906.8
steps_per_s: 382.9
sil_sample_ratio: 1.75
command: python -m torchrl_saev.train game=MsPacman +method=sl_all_kl seed=1 +sweep=evidence
  transfer.probe.interval=10000 transfer.probe.updates=false pretrain.checkpoint=MsPacman_sl_s1
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: editing and git; at nice 19 one config compose (--cfg job, about 2 CPU-s,
  22:02)
