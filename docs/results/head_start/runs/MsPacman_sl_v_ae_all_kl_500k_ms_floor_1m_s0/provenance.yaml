- started: '2026-12-22T03:04:23+00:00'
  command: python -m torchrl_saev.train -m +sweep=head_start game=MsPacman +method=sl_v_ae_all
    pretrain.checkpoint=MsPacman_sl_v_ae_s0 +candidate=kl_500k_ms_floor_1m demos.root=/work/shared/atari_human_demo
    demos.download=false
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
    file: /work/main/docs/results/pretrained/MsPacman_sl_v_ae_s0.pt
    sha256: 936a1c91812e132ba8ae7aac4b5f98bfa73bf79116233e6d0f58bb2eaf71053a
    published: MsPacman_sl_v_ae_s0
