# The SLURM launcher's code path on this machine: submitit's local executor runs each job
# in its own process (pip install -e '.[slurm]'). Jobs at a time: hydra.sweeper.max_batch_size.
#   python -m torchrl_saev.train -m +exp=smoke +sweep=fig1_baselines hydra/launcher=local \
#     hydra.sweeper.max_batch_size=2
defaults:
  - submitit_local

timeout_min: 2880
cpus_per_task: null
gpus_per_node: 0
mem_gb: null
