steps: 1000000
wall_time_s: 4221.2
steps_per_s: 254.0
sil_sample_ratio: 1.631
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all +candidate=kl_decay_500k
  seed=0 +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false
  pretrain.checkpoint=MsPacman_sl_v_code_s0 demos.root=/work/shared/atari_human_demo
  demos.download=false
beside: 'editing and git; at nice 19: reading the results pages and configs (a few
  CPU-s); nothing else'
