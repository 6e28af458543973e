- started: '2026-12-21T02:56:13+00:00'
  command: python -m torchrl_saev.train game=Pong +method=sl_v_all seed=0 +sweep=evidence
    pretrain.checkpoint=Pong_sl_v_s0 demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_train3/Pong_sl_v_all_s0
  commit: 1e961adff8dcf0994b6d3b00714b9cd1f649044f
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
    file: /work/wt_c/docs/results/pretrained/Pong_sl_v_s0.pt
    sha256: d3fc0ddd6e24c97126568ce07e5b10e0c0c0fb6aecdb8bb0cd7034459b854422
    published: Pong_sl_v_s0
