# @package _global_
# The KL penalty towards the transferred policy (TransferKLLoss) at the probe's coefficient,
# decayed over 1M agent steps rather than 100k (which held MsPacman [SL+V] at 651 at 100k,
# then let go once it had decayed).
transfer:
  kl_coeff: 1.0
  kl_decay_steps: 1_000_000
