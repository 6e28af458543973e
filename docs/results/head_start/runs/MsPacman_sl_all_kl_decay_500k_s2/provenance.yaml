- started: '2026-12-22T04:42:11+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_all_kl seed=2 +sweep=evidence
    transfer.probe.interval=10000 transfer.probe.updates=false pretrain.checkpoint=/work/runs_s42/cache/torchrl_saev/pretrain/MsPacman_sl_6cc07fd717a7b8e9.pt
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_s42/MsPacman_sl_all_kl_decay_500k_s2
  commit: 10f42241ba9a2119e9b636be0bff3bc3ee08343e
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
    file: /work/runs_s42/cache/torchrl_saev/pretrain/MsPacman_sl_6cc07fd717a7b8e9.pt
    sha256: 209bd300a8ec427868d05316a6419db3d1d01f0fe041659862c7c4e8871750fb
    published: null
