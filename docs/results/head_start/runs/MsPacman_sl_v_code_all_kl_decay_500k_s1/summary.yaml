steps: 1000000
wall_time_s: 3608.4
steps_per_s: 300.0
sil_sample_ratio: 1.512
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all_kl seed=1
  +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false pretrain.checkpoint=MsPacman_sl_v_code_s1
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: editing and git; at nice 19 a few CPU-s (reading configs and results files);
  nothing else
