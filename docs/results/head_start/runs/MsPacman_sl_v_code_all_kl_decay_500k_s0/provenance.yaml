- started: '2026-12-22T10:00:37+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all +candidate=kl_decay_500k
    seed=0 +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false
    pretrain.checkpoint=MsPacman_sl_v_code_s0 demos.root=/work/shared/atari_human_demo
    demos.download=false hydra.run.dir=/work/runs_s44/MsPacman_sl_v_code_all_kl_decay_500k_s0
  commit: 1bbd32bd5a13ebf256256cc3dfbd9309d6e1eda2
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
    file: /work/main/docs/results/pretrained/MsPacman_sl_v_code_s0.pt
    sha256: 01b760feb2f92fdb6e6dc94038551049e828bc8c6abb7688cc7451cf5ddc10cd
    published: MsPacman_sl_v_code_s0
