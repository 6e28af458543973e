- started: '2026-12-22T01:56:32+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_all +candidate=kl_500k_ms_floor_1m
    seed=1 +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false
    pretrain.checkpoint=MsPacman_sl_s1 demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s41/MsPacman_sl_all_kl_500k_ms_floor_1m_s1
  commit: 1440beb905400cef74d91ea302341cad5bd217ff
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
    file: /work/main/docs/results/pretrained/MsPacman_sl_s1.pt
    sha256: 9903b7ba503079c8edf16a711aa6a5eaf3f5530beb125e568d84afd79a567ac2
    published: MsPacman_sl_s1
