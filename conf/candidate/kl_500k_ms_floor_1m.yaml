# @package _global_
# Two that each helped, together: the KL penalty of kl_decay_500k (the winner, +method=sl_all_kl,
# which dipped below the baseline's seeds at 400k in seed 1) and the step's ceiling of
# ms_floor_1m (the highest 100k from [SL+V+AE]), so that the optimizer's growing step cannot
# pull the policy away while the penalty decays. Measured to 1M at seed 1 (docs/head_start.md):
# it holds the policy at the transferred one (KL < 0.04 to 500k) and ends below its step 0.
transfer:
  kl_coeff: 1.0
  kl_decay_steps: 500_000
  square_avg_floor_steps: 1_000_000
