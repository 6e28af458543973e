# @package _global_
# A small constant KL penalty towards the transferred policy: never released.
transfer:
  kl_coeff: 0.1
  kl_decay_steps: null
