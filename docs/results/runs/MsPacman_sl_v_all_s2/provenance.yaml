- started: '2026-12-25T12:29:53+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_all seed=2 pretrain.checkpoint=MsPacman_sl_v_s0
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s51/MsPacman_sl_v_all_s2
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
    file: /work/wt_q/docs/results/pretrained/MsPacman_sl_v_s0.pt
    sha256: e9b676ce65d15484d70d42c407efabb8460c9fa402c45120d194000186920fbe
    published: MsPacman_sl_v_s0
