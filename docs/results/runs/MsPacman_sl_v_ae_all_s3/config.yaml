algo:
  name: a3ctb_sil
  label: A3CTB+SIL
  transformed: true
  clip_rewards: false
  sil:
    enabled: true
    capacity: 1000000
    batch_size: 512
    minibatches: 4
    min_size: 2048
    value_coeff: 0.5
    min_count: 1
    advantage_clip: null
    max_nlogp: null
    entropy_coeff: 0.0
    prioritized: false
    alpha: 0.6
    beta: 0.4
    mode: async
    rounds_per_update: 0.05
    max_sample_ratio: null
    load_demos: true
pretrain:
  name: sl_v_ae
  label: '[SL+V+AE]'
  supervised: true
  value: true
  reconstruction: true
  supervised_weight: 1.0
  value_weight: 1.0
  reconstruction_weight: 1.0
  reconstruction_reduction: mean
  value_loss: squared
  l2: 1.0e-05
  lr: 0.0005
  eps: 1.0e-05
  betas:
  - 0.9
  - 0.999
  updates: 50000
  batch_size: 32
  holdout_episodes: []
  eval_interval: 1000
  log_interval: 100
  checkpoint_interval: 5000
  checkpoint: MsPacman_sl_v_ae_s0
  cache_dir: null
transfer:
  critic_warmup: 0
  kl_coeff: 0.0
  kl_decay_steps: null
  kl_target: null
  lr_scale: 1.0
  lr_scale_steps: 0
  hold_square_avg_steps: 0
  square_avg_floor_steps: 0
  demo_coeff: 0.0
  demo_decay_steps: null
  probe:
    interval: null
    states: 512
    updates: true
  name: all
  mode: all
  normalize_fc2: auto
game: MsPacman
seed: 3
total_steps: 1000000
device: cpu
precision: fp32
resume: null
run_dir: /work/runs_s51/MsPacman_sl_v_ae_all_s3
env:
  input_size: 88
  frame_stack: 4
  noop_max: 30
  episodic_life: true
collector:
  num_actors: 16
  num_workers: 1
  t_max: 20
  device: cpu
loss:
  entropy_coeff: 0.01
  critic_coeff: 0.5
  compile_targets: true
  gamma: 0.99
  reward_shift: 0.0
optim:
  kind: tf
  lr: 0.0007
  alpha: 0.99
  eps: 1.0e-05
  momentum: 0.0
  max_grad_norm: 0.5
  anneal_lr: true
  anneal_steps: 50000000
  compile_step: true
eval:
  interval: 100000
  steps: 25000
  at_start: true
  num_envs: 1
  background: true
  video: false
logger:
  backend: csv
  dir: /work/runs_s51/MsPacman_sl_v_ae_all_s3/logs
  project: torchrl_saev
  run_name: null
  mode: online
  tracking_uri: null
  log_interval: 10000
checkpoint:
  keep_memory: true
demos:
  source: null
  root: /work/shared/atari_human_demo
  download: false
  verify: true
  episodes:
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
