# @package _global_
# A tiny budget on Pong for tests: 2 workers of 2 actors, a few thousand steps.
game: Pong
total_steps: 3000
collector:
  num_actors: 4
  num_workers: 2
eval:
  interval: 1500
  steps: 200
  at_start: false
logger:
  log_interval: 500
