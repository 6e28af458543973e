- started: '2026-12-21T23:35:22+00:00'
  command: python -m torchrl_saev.train game=Pong +method=sl_v_all +candidate=kl_decay_500k
    seed=0 +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false
    pretrain.checkpoint=Pong_sl_v_s0 demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s40/Pong_sl_v_all_kl_decay_500k_s0
  commit: 1f9971677d065e9322b1bd4f33b4b496b6497c1b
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
    file: /work/main/docs/results/pretrained/Pong_sl_v_s0.pt
    sha256: d3fc0ddd6e24c97126568ce07e5b10e0c0c0fb6aecdb8bb0cd7034459b854422
    published: Pong_sl_v_s0
