- started: '2026-12-21T15:14:16+00:00'
  command: python -m torchrl_saev.train -m +sweep=head_start game=MsPacman +method=sl_all
    pretrain.checkpoint=MsPacman_sl_s0 demos.root=/work/shared/atari_human_demo demos.download=false
    +candidate=kl_decay_1m
  commit: dd2e89fad195beb4e9f8f94138b66b6f0f175e0f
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
  network:
    file: /work/main/docs/results/pretrained/MsPacman_sl_s0.pt
    sha256: 0be33439ad7e0358a071443147bc347d7459858da3b85ac720d4fafcc6af66b6
    published: MsPacman_sl_s0
