- started: '2026-12-25T05:29:19+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=4
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s49/MsPacman_baseline_demos_s4
  commit: d0f8cb502a5e54aee40d0310183fab512c99714a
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
