steps: 300160
wall_time_s: 778.1
steps_per_s: 430.9
sil_sample_ratio: 1.981
command: python -m torchrl_saev.train +candidate=kl_500k_ms_floor_1m +sweep=head_start
  game=MsPacman +method=sl_v_ae_all pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=/work/shared/atari_human_demo
  demos.download=False
beside: nothing (editing only)
