steps: 300160
wall_time_s: 2021.1
steps_per_s: 144.3
sil_sample_ratio: 2.101
command: python -m torchrl_saev.train +candidate=kl_decay_1m +sweep=head_start game=MsPacman
  +method=sl_all pretrain.checkpoint=MsPacman_sl_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: 'the full test suite (pytest -n 2, 15:14-15:43, 29 of its 35 minutes, started
  by mistake beside it: a queue step waited for the wrong line) and one 15-minute
  pytest of two files at nice 19: a screen, not a clean row; 104-150 agent steps/s
  beside the suite'
