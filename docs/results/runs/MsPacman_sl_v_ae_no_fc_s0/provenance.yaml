- started: '2026-12-21T16:10:55+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_no_fc seed=0
    +sweep=evidence pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
    demos.download=false hydra.run.dir=/work/runs_s38/MsPacman_sl_v_ae_no_fc_s0
  commit: 5c2a84ccea0937795421ae882ec2b915abe55f8a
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
    file: /work/main/docs/results/pretrained/MsPacman_sl_v_ae_s0.pt
    sha256: 936a1c91812e132ba8ae7aac4b5f98bfa73bf79116233e6d0f58bb2eaf71053a
    published: MsPacman_sl_v_ae_s0
