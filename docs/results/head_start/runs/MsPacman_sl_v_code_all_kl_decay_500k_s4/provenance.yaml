- started: '2026-12-24T04:08:43+00:00'
  command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all_kl seed=4
    pretrain.checkpoint=MsPacman_sl_v_code_s1 transfer.probe.interval=10000 transfer.probe.updates=false
    +sweep=evidence demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_s48/MsPacman_sl_v_code_all_kl_decay_500k_s4
  commit: 28f61af4ca993ab1a2ec082bd5e0c5738e18ff80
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
    file: /work/wt_q/docs/results/pretrained/MsPacman_sl_v_code_s1.pt
    sha256: 92755e8d1a2ab89190501db1199b36e44c319aac4599e2b0cae795aa3107940b
    published: MsPacman_sl_v_code_s1
