- started: '2026-12-18T12:41:16+00:00'
  command: python -m torchrl_saev.train game=MsPacman algo=a3ctb_sil algo.sil.load_demos=true
    pretrain=sl transfer=all seed=0 total_steps=30000 optim.anneal_steps=50_000_000
    eval.interval=50000 eval.steps=5000 transfer.probe.interval=1000 run_dir=/work/evidence/s7/MsPacman_sl/paper
    resume=auto demos.root=/work/shared/atari_human_demo demos.download=false
  commit: aef3aec290a79424a19c2cb9b138f9bd4351fb86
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
