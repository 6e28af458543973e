# SLURM through submitit (pip install -e '.[slurm]'):
#   python -m torchrl_saev.train -m +exp=mspacman +sweep=fig1_baselines hydra/launcher=slurm \
#     hydra.launcher.partition=<partition> hydra.sweep.dir=multirun/fig1_mspacman
# A job that SLURM preempts is requeued by submitit; one that reaches its time limit is
# requeued up to max_num_timeout times. The sweeps run with resume=auto, so a requeued job
# continues from its last checkpoint in its own run directory.
defaults:
  - submitit_slurm

partition: null
timeout_min: 2880          # 48 h: one 50M-step run on 8 CPU cores (docs/reproducing.md, expected wall time)
cpus_per_task: 8           # the learner, the actor workers and the testing process
gpus_per_node: 0           # 1 with device=cuda
mem_gb: 32                 # 10^6 SIL transitions take 8 GB (benchmarks/README.md)
array_parallelism: 33      # the paper's 33 runs per game at once
max_num_timeout: 20        # requeues after a time limit; preemptions are always requeued
