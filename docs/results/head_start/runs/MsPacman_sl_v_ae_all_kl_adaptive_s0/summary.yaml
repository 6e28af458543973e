steps: 300160
wall_time_s: 989.1
steps_per_s: 325.7
sil_sample_ratio: 2.039
command: python -m torchrl_saev.train +candidate=kl_adaptive +sweep=head_start game=MsPacman
  +method=sl_v_ae_all pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: 'editing and git; at nice 19: collecting a run, the head-start table, a figure
  (about 10 CPU-s) and tests/test_results_page.py (4 tests, 8 CPU-s over 2.6 min wall)'
