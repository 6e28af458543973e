steps: 300160
wall_time_s: 653.5
steps_per_s: 506.1
sil_sample_ratio: 1.433
command: python -m torchrl_saev.train +candidate=paper +sweep=head_start game=MsPacman
  +method=sl_v_code_all pretrain.checkpoint=/work/runs_s42/cache/torchrl_saev/pretrain/MsPacman_sl_v_code_6251ff732f8ff501.pt
  demos.root=/work/shared/atari_human_demo demos.download=False
beside: 'editing and git; at nice 19: collecting the run before it (4.5 CPU-s), two
  goal tables and seed means (about 3 CPU-s)'
