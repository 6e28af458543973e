- started: '2026-12-21T20:22:10+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=baseline seed=1 +sweep=evidence
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_s39/MsPacman_baseline_s1
  commit: 9d3931b95e8ffc39dd03a183cf0ded1175726f11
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
