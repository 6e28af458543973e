steps: 1000000
wall_time_s: 3524.9
steps_per_s: 307.5
sil_sample_ratio: 1.5
command: python -m torchrl_saev.train game=MsPacman +method=sl_v_code_all_kl seed=2
  +sweep=evidence transfer.probe.interval=10000 transfer.probe.updates=false pretrain.checkpoint=MsPacman_sl_v_code_s2
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: nothing (editing, git and reading files)
