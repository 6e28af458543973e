# @package _global_
# As kl_decay_1m, the penalty released by 500k agent steps: kl_decay_1m from [SL] held the
# head start through 200k but stayed below the paper's [SL] run from 300k on, while the
# paper's run climbed (docs/head_start.md).
transfer:
  kl_coeff: 1.0
  kl_decay_steps: 500_000
