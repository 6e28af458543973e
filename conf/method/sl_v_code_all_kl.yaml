# @package _global_
# Beyond the paper: the authors' code's [SL+V] (conf/method/sl_v_code_all.yaml:
# its pre-training, SIL's value coefficient and batch, the reward shift) with the KL penalty
# towards the transferred policy decayed over the first 500k agent steps
# (conf/candidate/kl_decay_500k.yaml) (docs/results.md, "Beyond the paper").
#   python -m torchrl_saev.train +exp=mspacman +method=sl_v_code_all_kl
defaults:
  - sl_v_code_all
  - /candidate: kl_decay_500k
  - _self_
