- started: '2026-12-18T03:34:25+00:00'
  command: python -m torchrl_saev.train game=MsPacman algo=a3ctb_sil algo.sil.load_demos=true
    pretrain=sl_v transfer=all seed=0 total_steps=200000 optim.anneal_steps=50_000_000
    eval.interval=100000 eval.steps=25000 run_dir=/work/evidence/s6/MsPacman_sl_v_200k/kl
    resume=auto demos.root=/work/shared/atari_human_demo demos.download=false transfer.kl_coeff=1.0
    transfer.kl_decay_steps=100000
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
