- started: '2026-12-17T22:07:38+00:00'
  command: python -m torchrl_saev.train game=MsPacman pretrain=sl_v transfer=all seed=0
    total_steps=30000 optim.anneal_steps=50_000_000 eval.interval=50000 eval.steps=5000
    transfer.probe.interval=1000 run_dir=/work/evidence/head_start_mspacman/no_sil
    resume=auto demos.root=/work/shared/atari_human_demo algo=a3ctb
  commit: f199c83f3b168278f0599f070afc6eedc3647e64
  modified: false
  version: 0.1.0
  host: vm
  cpus: 2
  cpu: AMD EPYC
  cuda: null
  python: 3.11.7
  torch: 2.14.1+cu130
  torchrl: 0.15.0
  tensordict: 0.15.7
