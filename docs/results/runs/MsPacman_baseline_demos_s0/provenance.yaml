- started: '2026-12-17T20:56:40+00:00'
  command: python -m torchrl_saev.train -m +sweep=evidence game=MsPacman +method=sl_v_all,baseline_demos
    demos.root=/work/shared/atari_human_demo
  commit: 83e663b54141e1c9faab7379620f1caeca7c81b4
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
- started: '2026-12-17T22:39:15+00:00'
  command: python -m torchrl_saev.train -m +sweep=evidence game=MsPacman +method=baseline_demos,sl_v_ae_all
    demos.root=/work/shared/atari_human_demo
  commit: 83e663b54141e1c9faab7379620f1caeca7c81b4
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
