# Ray (pip install -e '.[ray]') on a running cluster (`ray start --head` on the head node,
# `ray start --address=<head>:6379` on the others), or a local one when address is null:
#   python -m torchrl_saev.train -m +exp=pong +sweep=fig1_baselines hydra/launcher=ray \
#     hydra.launcher.ray.init.address=auto
defaults:
  - ray

ray:
  init:
    address: null          # auto: the cluster this node belongs to; null: start a local one
  remote:
    num_cpus: 8            # per job: the learner, the actor workers and the testing process
    num_gpus: 0            # 1 with device=cuda
