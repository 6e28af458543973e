- started: '2026-12-25T09:12:16+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_all seed=1 pretrain.checkpoint=MsPacman_sl_v_s0
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s50/MsPacman_sl_v_all_s1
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
    file: /work/wt_q/docs/results/pretrained/MsPacman_sl_v_s0.pt
    sha256: e9b676ce65d15484d70d42c407efabb8460c9fa402c45120d194000186920fbe
    published: MsPacman_sl_v_s0
