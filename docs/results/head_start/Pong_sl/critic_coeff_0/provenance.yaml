- started: '2026-12-18T03:25:32+00:00'
  command: python -m torchrl_saev.train game=Pong algo=a3ctb_sil algo.sil.load_demos=true
    pretrain=sl transfer=all seed=0 total_steps=30000 optim.anneal_steps=50_000_000
    eval.interval=50000 eval.steps=5000 transfer.probe.interval=1000 run_dir=/work/evidence/s6/Pong_sl/critic_coeff_0
    resume=auto pretrain.updates=20000 demos.root=/work/shared/atari_human_demo demos.download=false
    loss.critic_coeff=0
  commit: 3864f255620e78dd0e73c74fb30a5e5c00891e21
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
