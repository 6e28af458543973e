steps: 1000000
wall_time_s: 2371.1
steps_per_s: 480.3
sil_sample_ratio: 1.643
command: python -m torchrl_saev.train game=MsPacman +method=sl_all_kl seed=2 +sweep=evidence
  transfer.probe.interval=10000 transfer.probe.updates=false pretrain.checkpoint=/work/runs_s42/cache/torchrl_saev/pretrain/MsPacman_sl_6cc07fd717a7b8e9.pt
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19: three pretrain.csv/results-page commands (a
  few CPU-s, 04:45-04:47), reading the pre-training logs (1 CPU-s)'
