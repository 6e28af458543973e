# @package _global_
# At the named cause (docs/results.md, "When it does not agree"): RMSProp's step ceiling grown geometrically from lr to
# lr / sqrt(2 eps) over the first 300k agent steps (transfer.square_avg_floor_steps) rather
# than within ~20k, where it erases the transferred policy.
transfer:
  square_avg_floor_steps: 300_000
