# @package _global_
# The KL penalty towards the transferred policy with its coefficient adapted to hold a KL of
# 0.02 (PPO's adaptive rule, as Kickstarting keeps a student near its teacher): about the
# KL at which Pong's and MsPacman's policies still held in the probe's runs (0.01 at 10k steps).
transfer:
  kl_coeff: 1.0
  kl_target: 0.02
# Measured from [SL+V+AE] (docs/head_start.md): SIL, which the penalty does not reach, keeps the
# KL at 0.1-0.3, so the coefficient sits at its ceiling (1e8) and A3C's updates only distil.
