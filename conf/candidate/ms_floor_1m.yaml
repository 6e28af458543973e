# @package _global_
# As ms_floor_300k, the step's ceiling released over the first 1M agent steps.
transfer:
  square_avg_floor_steps: 1_000_000
