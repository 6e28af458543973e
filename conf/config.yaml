# torchrl_saev: the paper's Table 2 values are the defaults.
# Groups: algo (a3c, a3ctb, a3c_sil, a3ctb_sil), pretrain (none, sl, sl_v, sl_v_ae, ae),
# transfer (all, no_fc), exp (pong, mspacman, smoke).
defaults:
  - _schema  # the keys' types (torchrl_saev/settings/schema.py): a wrong one fails at compose
  - algo: a3ctb
  - pretrain: none
  - transfer: all
  - _self_

game: Pong
seed: 0
total_steps: 50_000_000     # agent steps (4 frames each), the paper's x-axis
device: cpu                 # learner device; "cuda" when available
precision: fp32             # the learners' arithmetic: fp32 (the paper's), or bf16 autocast of
                            # their forward (fp32 weights, gradients and optimizer state;
                            # torchrl_saev/models/precision.py) where the device has bf16 units
resume: null                # a run directory to continue from; auto: run_dir's own checkpoint
                            # if it has one (a requeued or relaunched sweep job), else start
run_dir: ${hydra:runtime.output_dir}

env:
  input_size: 88
  frame_stack: 4
  noop_max: 30
  episodic_life: true

collector:
  num_actors: 16            # A3C's k actor-learners
  num_workers: 1            # processes the actors are packed into; on 2 cores one worker
                            # beside the learner ran 345 agent steps/s, two ran 177
                            # (benchmarks/throughput.py); raise it on bigger machines
  t_max: 20
  device: cpu               # where actors run their policy

loss:
  gamma: 0.99
  entropy_coeff: 0.01
  critic_coeff: 0.5
  reward_shift: 0.0         # the authors' code option: r + c*sign(r) (1.89 or 2.0); 0 = off
  compile_targets: true     # the targets' backward recursion through torch.compile (eager fallback)

optim:
  kind: tf                  # tf: the authors' tf.train.RMSPropOptimizer; torch: torch.optim.RMSprop (earlier versions)
  lr: 7.0e-4
  alpha: 0.99               # RMSProp decay
  eps: ${saev.per_game:${game},optim.eps,1.0e-5}  # 1e-5, Pong's 1e-4 (torchrl_saev/settings/per_game.py)
  momentum: 0.0
  max_grad_norm: 0.5
  anneal_lr: true           # linearly to 0 over anneal_steps
  anneal_steps: null        # null: total_steps (the authors' run length). A short study that is
                            # the prefix of a paper run sets 50_000_000: the paper's lr at every
                            # step. Fixed when the run starts: a resume with another
                            # total_steps keeps it
  compile_step: true        # fuse the RMSProp update with torch.compile (CPU; eager fallback)

eval:
  interval: 1_000_000       # agent steps between testing scores
  steps: 125_000            # agent steps of play per testing score (sampled actions)
  at_start: true            # testing score at step 0 (after transfer)
  num_envs: 1               # the authors' one testing env (one unfinished game dropped); n > 1
                            # plays n games side by side sharing eval.steps (biased against long games)
  background: true          # play the test in its own process on a snapshot of that step's weights
                            # while training goes on; false: in the trainer's thread, blocking
  video: false              # record each test's first game (raw RGB screens) as
                            # videos/step_<N>_score_<S>.mp4, and to TensorBoard / W&B
                            # (the extra torchrl_saev[video]; needs eval.num_envs=1)

logger:
  backend: csv              # csv | tensorboard | wandb | mlflow (the last three: the extras
                            # torchrl_saev[tensorboard], [wandb], [mlflow])
  dir: ${run_dir}/logs      # TorchRL logger output: <dir>/train/scalars/... (csv),
                            # <dir>/train (tensorboard), <dir>/wandb, <dir>/mlflow.db
  log_interval: 10_000      # agent steps between training log lines
  project: torchrl_saev     # W&B project, MLflow experiment
  run_name: null            # W&B / MLflow run name; null: the run directory's name
                            # (the pre-training's run: <name>-pretrain)
  mode: online              # W&B: online or offline (`wandb sync <dir>/wandb/offline-run-*`)
  tracking_uri: null        # MLflow; null: sqlite:///<dir>/mlflow.db

checkpoint:
  keep_memory: true         # save the SIL memory with each checkpoint

demos:
  source: null              # null: the public pkl/h5 files (root, download, verify below);
                            # minari:<dataset id>: a local Minari dataset ($MINARI_DATASETS_PATH),
                            # e.g. one made by `python -m torchrl_saev.demos export --format minari`
  root: null                # default: $TORCHRL_SAEV_DATA or $XDG_CACHE_HOME (~/.cache)/torchrl_saev/atari_human_demo
  download: true
  verify: true              # check the files against the pinned manifest (digests)
                            # false to skip, for one's own recordings, which have no manifest
  episodes: ${saev.per_game:${game},demos.episodes,null}  # the paper's ids; other games: set them

hydra:
  run:
    dir: runs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${game}_${algo.name}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}_${game}_${algo.name}_${pretrain.name}_${transfer.name}_s${seed}
  job:
    chdir: false
