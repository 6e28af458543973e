# @package _global_
# The KL penalty towards the transferred policy with its coefficient adapted to hold a KL of
# 0.02 (PPO's adaptive rule, as Kickstarting keeps a student near its teacher): about the
# KL at which Pong's and MsPacman's policies still held in issue 18 (0.01 at 10k steps).
transfer:
  kl_coeff: 1.0
  kl_target: 0.02
