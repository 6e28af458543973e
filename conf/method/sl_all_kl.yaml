# @package _global_
# Beyond the paper: [SL] all layers, A3CTB+SIL with the demonstrations in D, and
# the KL penalty towards the transferred policy decayed over the first 500k agent steps
# (conf/candidate/kl_decay_500k.yaml), which keeps the pre-trained policy's head start where
# the paper's method loses it in the first 100k steps (docs/results.md, "Beyond the paper").
#   python -m torchrl_saev.train +exp=mspacman +method=sl_all_kl
defaults:
  - sl_all
  - /candidate: kl_decay_500k
  - _self_
