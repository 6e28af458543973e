# Ray (pip install -e '.[ray]'; named apart from the plugin's own `ray`, which it extends) on a running cluster (`ray start --head` on the head node,
# `ray start --address=<head>:6379` on the others), or a local one when address is null:
#   python -m torchrl_saev.train -m +exp=pong +sweep=fig1_baselines hydra/launcher=ray_cluster \
#     hydra.launcher.ray.init.address=auto
defaults:
  - ray

ray:
  init:
    address: null          # auto: the cluster this node belongs to; null: start a local one
  remote:
    num_cpus: 8            # per job: the learner, the actor workers and the testing process
    num_gpus: 0            # 1 with device=cuda
