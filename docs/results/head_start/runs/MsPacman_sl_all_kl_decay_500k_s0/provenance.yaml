- started: '2026-12-21T19:03:47+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_all seed=0 +sweep=evidence
    +candidate=kl_decay_500k transfer.probe.interval=10000 transfer.probe.updates=false
    pretrain.checkpoint=MsPacman_sl_s0 demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s39/MsPacman_sl_all_kl_decay_500k_s0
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
  network:
    file: /work/main/docs/results/pretrained/MsPacman_sl_s0.pt
    sha256: 0be33439ad7e0358a071443147bc347d7459858da3b85ac720d4fafcc6af66b6
    published: MsPacman_sl_s0
