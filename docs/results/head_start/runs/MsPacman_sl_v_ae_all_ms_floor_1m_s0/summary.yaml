steps: 300160
wall_time_s: 767.5
steps_per_s: 425.2
sil_sample_ratio: 1.588
command: python -m torchrl_saev.train +candidate=ms_floor_1m +sweep=head_start game=MsPacman
  +method=sl_v_ae_all pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: 'editing and git; at nice 19: collecting a run and reading its logs (a few
  CPU-s)'
