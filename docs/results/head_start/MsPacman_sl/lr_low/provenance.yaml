- started: '2026-12-18T14:46:13+00:00'
  command: python -m torchrl_saev.train game=MsPacman algo=a3ctb_sil algo.sil.load_demos=true
    pretrain=sl transfer=all seed=0 total_steps=30000 optim.anneal_steps=50_000_000
    eval.interval=50000 eval.steps=5000 transfer.probe.interval=1000 run_dir=/work/evidence/s7/MsPacman_sl/lr_low
    resume=auto demos.root=/work/shared/atari_human_demo demos.download=false transfer.lr_scale=0.1
    transfer.lr_scale_steps=20000
  commit: 99de82b9299564ad3eb7e1d5210e16f8a3a134b9
  modified: true
  version: 0.1.0
  host: vm
  cpus: 2
  cpu: AMD EPYC
  cuda: null
  python: 3.11.7
  torch: 2.14.1+cu130
  torchrl: 0.15.0
  tensordict: 0.15.7
