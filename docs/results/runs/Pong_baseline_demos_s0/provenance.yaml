- started: '2026-12-21T11:08:48+00:00'
  command: python -m torchrl_saev.train game=Pong +method=baseline_demos seed=0 +sweep=evidence
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_q8/Pong_baseline_demos_s0
  commit: 1235e9f6cea1cd8c06b68251013cbf0130be7a2d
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
