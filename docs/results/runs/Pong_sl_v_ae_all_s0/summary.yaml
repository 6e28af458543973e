steps: 1000000
wall_time_s: 3069.0
steps_per_s: 368.4
sil_sample_ratio: 1.657
command: python -m torchrl_saev.train game=Pong +method=sl_v_ae_all seed=0 +sweep=evidence
  pretrain.checkpoint=Pong_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19, a few CPU-seconds each: one regeneration of
  this page''s tables (10:17) and one import check (10:50); a fresh machine, 10:15-11:07'
