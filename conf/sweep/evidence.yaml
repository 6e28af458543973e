# @package _global_
# The evidence study (docs/results.md): the first 1M agent steps of the paper's 50M-step
# runs, with the paper's learning rate at every step (annealed over 50M, not over 1M).
#   python -m torchrl_saev.train -m +sweep=evidence
# The same command continues a stopped sweep (a fixed sweep directory and resume=auto).
# Runs go in order: MsPacman's, then Pong's; the baseline and [SL+V] first. Then, as the
# machine allows, e.g.:
#   python -m torchrl_saev.train -m +sweep=evidence +method=sl_all,sl_v_ae_no_fc
#   python -m torchrl_saev.train -m +sweep=evidence total_steps=2_000_000
# Each job pre-trains through the shared cache ($TORCHRL_SAEV_CACHE), the paper's 50,000
# updates; testing scores are 25,000-step tests on one env (125,000 in the paper).
hydra:
  sweep:
    dir: ${oc.env:TORCHRL_SAEV_EVIDENCE,evidence}
    subdir: ${game}_${hydra:runtime.choices.method}_s${seed}
  sweeper:
    params:
      game: MsPacman,Pong
      +method: baseline,sl_v_all,baseline_demos,sl_v_ae_all
      seed: 0

total_steps: 1_000_000
optim:
  anneal_steps: 50_000_000
eval:
  interval: 100_000
  steps: 25_000
  num_envs: 1
resume: auto
