- started: '2026-12-21T00:34:04+00:00'
  command: python -m torchrl_saev.train game=Pong +method=baseline seed=0 +sweep=evidence
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_train3/Pong_baseline_s0
  commit: f202244416bf5f32dc1464a6e1a7b617dd199edc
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
- started: '2026-12-21T02:39:25+00:00'
  command: python -m torchrl_saev.train game=Pong +method=baseline seed=0 +sweep=evidence
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_train3/Pong_baseline_s0
    resume=auto
  commit: f202244416bf5f32dc1464a6e1a7b617dd199edc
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
