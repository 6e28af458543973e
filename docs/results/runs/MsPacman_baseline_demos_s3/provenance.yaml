- started: '2026-12-24T04:41:46+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=3
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s48/MsPacman_baseline_demos_s3
  commit: 28f61af4ca993ab1a2ec082bd5e0c5738e18ff80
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
