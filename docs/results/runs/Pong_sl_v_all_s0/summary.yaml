steps: 1000000
wall_time_s: 5407.5
steps_per_s: 200.4
sil_sample_ratio: 1.535
command: python -m torchrl_saev.train game=Pong +method=sl_v_all seed=0 +sweep=evidence
  pretrain.checkpoint=Pong_sl_v_s0 demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing, git and ruff; at nice 19: duplicates (about 2.5 min), a few-second
  parse of a profile and the head-start table command, and three pytest runs of this
  session''s new tests (3 s, 75 s and 97 s wall, 03:12-03:27)'
