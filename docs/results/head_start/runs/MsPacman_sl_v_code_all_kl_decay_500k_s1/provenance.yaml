- started: '2026-12-22T12:58:32+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all_kl seed=1
    +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false pretrain.checkpoint=MsPacman_sl_v_code_s1
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_s45/MsPacman_sl_v_code_all_kl_decay_500k_s1
  commit: fdd1103064f96e5c6c0e4af894d74ab94d8e6cbf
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
    file: /work/main/docs/results/pretrained/MsPacman_sl_v_code_s1.pt
    sha256: 4b53e7ab4fd2e4fb728e6391b5f69f9026c0bc70dce205b596c110ae8e9fbfb5
    published: MsPacman_sl_v_code_s1
