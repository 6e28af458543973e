steps: 1000000
wall_time_s: 2930.3
steps_per_s: 363.8
sil_sample_ratio: 1.848
command: python -m torchrl_saev.train game=Pong +method=sl_v_all +candidate=kl_decay_500k
  seed=0 +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false
  pretrain.checkpoint=Pong_sl_v_s0 demos.root=/work/shared/atari_human_demo demos.download=false
beside: editing and git only
