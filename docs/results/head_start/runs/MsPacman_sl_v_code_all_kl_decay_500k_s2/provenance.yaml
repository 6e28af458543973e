- started: '2026-12-23T13:46:19+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all_kl seed=2
    +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false pretrain.checkpoint=MsPacman_sl_v_code_s2
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_s46/MsPacman_sl_v_code_all_kl_decay_500k_s2
  commit: 4e8fa42274a2ec2ec5a0a983e701e0bf4fa953b8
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
    file: /work/main/docs/results/pretrained/MsPacman_sl_v_code_s2.pt
    sha256: 0fce5ed5eec8bcd47ed63c833010a7cc6c0d7f9ab075cf4ab522fa4d72859123
    published: MsPacman_sl_v_code_s2
