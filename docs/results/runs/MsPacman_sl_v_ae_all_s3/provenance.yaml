- started: '2026-12-25T13:20:13+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_all seed=3 pretrain.checkpoint=MsPacman_sl_v_ae_s0
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s51/MsPacman_sl_v_ae_all_s3
  commit: 0d89f96d88789ddbd6b64a31bd52466a6f0b203f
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
    file: /work/wt_q/docs/results/pretrained/MsPacman_sl_v_ae_s0.pt
    sha256: b597ddfabd27c1842cfe8462bfa7bd86dca7dd2a8757fa789f282afab86feb32
    published: MsPacman_sl_v_ae_s0
