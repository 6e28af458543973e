- started: '2026-12-22T05:42:43+00:00'
  command: python -m torchrl_saev.train -m +sweep=head_start game=MsPacman +method=sl_v_code_all
    +candidate=kl_decay_500k pretrain.checkpoint=/work/runs_s42/cache/torchrl_saev/pretrain/MsPacman_sl_v_code_6251ff732f8ff501.pt
    demos.root=/work/shared/atari_human_demo demos.download=false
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
    file: /work/runs_s42/cache/torchrl_saev/pretrain/MsPacman_sl_v_code_6251ff732f8ff501.pt
    sha256: 88cdeded20ffecfe14cb8a319a75dcfe4f7b35ccc267a161948ae95da57f49a3
    published: null
