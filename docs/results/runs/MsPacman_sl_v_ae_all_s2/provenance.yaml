- started: '2026-12-25T10:05:24+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_all seed=2 pretrain.checkpoint=MsPacman_sl_v_ae_s0
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s50/MsPacman_sl_v_ae_all_s2
  commit: a552d54db39cf71edd7e40d7c5451f043f6b680d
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
