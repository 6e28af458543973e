# @package _global_
# Candidates that keep a transferred policy's head start (conf/candidate/), side by
# side at 300k agent steps from one published network, on the study's protocol
# (conf/sweep/evidence.yaml: seed 0, the paper's lr annealed over 50M, 25,000-step tests
# every 100k on one env), e.g.
#   python -m torchrl_saev.train -m +sweep=head_start game=MsPacman +method=sl_v_ae_all \
#       pretrain.checkpoint=MsPacman_sl_v_ae_s0 demos.root=<demos>
# The same command continues a stopped sweep; +candidate=<names> picks some.
hydra:
  sweep:
    dir: ${oc.env:TORCHRL_SAEV_HEAD_START,head_start}
    subdir: ${game}_${hydra:runtime.choices.method}_${hydra:runtime.choices.candidate}_s${seed}
  sweeper:
    params:
      +candidate: paper,kl_decay_1m,kl_decay_500k,kl_constant,kl_adaptive,ms_floor_300k,ms_floor_1m,demo_decay_1m,kl_500k_ms_floor_1m

# the study's protocol (evidence.yaml), to 300k
total_steps: 300_000
optim:
  anneal_steps: 50_000_000
eval:
  interval: 100_000
  steps: 25_000
  num_envs: 1
resume: auto
# the candidates' entropy, KL from the transferred policy and demo accuracy every 10k steps,
# without the per-learner norms (they copy the parameters at every step and slow the run)
transfer:
  probe:
    interval: 10_000
    updates: false
