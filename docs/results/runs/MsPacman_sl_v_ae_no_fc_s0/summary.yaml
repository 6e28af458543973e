steps: 1000000
wall_time_s: 3623.7
steps_per_s: 299.1
sil_sample_ratio: 1.739
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_ae_no_fc seed=0 +sweep=evidence
  pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=false
beside: 'editing and git; at nice 19 a few CPU-seconds: ruff, four report tests (5
  s) and --help checks'
