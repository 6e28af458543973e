- started: '2026-12-21T10:15:39+00:00'
  command: python -m torchrl_saev.train game=Pong +method=sl_v_ae_all seed=0 +sweep=evidence
    pretrain.checkpoint=Pong_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo demos.download=false
    hydra.run.dir=/work/runs_q8/Pong_sl_v_ae_all_s0
  commit: 1235e9f6cea1cd8c06b68251013cbf0130be7a2d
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
    file: /work/wt_q7/docs/results/pretrained/Pong_sl_v_ae_s0.pt
    sha256: 6142cb4d0ad0c3e449c0bd48ce6ad0e7aec01d9d4e1832346e90fd723629c4a3
    published: Pong_sl_v_ae_s0
