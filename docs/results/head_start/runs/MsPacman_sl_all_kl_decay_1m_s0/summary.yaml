steps: 1000000
wall_time_s: 3925.8
steps_per_s: 307.0
sil_sample_ratio: 2.117
command: python -m torchrl_saev.train game=MsPacman +method=sl_all seed=0 +sweep=evidence
  +candidate=kl_decay_1m transfer.probe.interval=10000 transfer.probe.updates=false
  pretrain.checkpoint=MsPacman_sl_s0 demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19: collecting the run before it, this page''s tables
  and figures (17:14-17:20, about 15 CPU-seconds), 13 config tests (17:33-17:35, 71
  s wall) and a few config compositions (seconds)'
