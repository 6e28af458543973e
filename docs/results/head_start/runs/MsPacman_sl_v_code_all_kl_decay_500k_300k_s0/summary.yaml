steps: 300160
wall_time_s: 790.2
steps_per_s: 392.4
sil_sample_ratio: 1.839
command: python -m torchrl_saev.train +candidate=kl_decay_500k +sweep=head_start game=MsPacman
  +method=sl_v_code_all pretrain.checkpoint=/work/runs_s42/cache/torchrl_saev/pretrain/MsPacman_sl_v_code_6251ff732f8ff501.pt
  demos.root=/work/shared/atari_human_demo demos.download=False
beside: editing and git; at nice 19 the beyond figure (about 10 CPU-s)
