- started: '2026-12-24T01:53:03+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=baseline_demos seed=1
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s47/MsPacman_baseline_demos_s1
  commit: 5090329137a69c0f037e6884b36663d6cabad37a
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
