# Beyond the paper, all off by default: options that keep a transferred policy through
# its first A3CTB+SIL updates, and the ablations that measure what erases it (
# torchrl_saev/training/head_start_schedule.py). Each transfer option file starts from these.
defaults:
  - _schema  # torchrl_saev/settings/schema.py: TransferSettings
  - _self_

critic_warmup: 0            # agent steps at the start in which only the value head (fc3) learns:
                            # A3C's and SIL's gradients to the trunk and policy head are dropped
kl_coeff: 0.0               # KL(pi_transferred || pi) penalty on the A3C updates (TransferKLLoss)
kl_decay_steps: null        # kl_coeff annealed linearly to 0 over these agent steps; null: constant
kl_target: null             # a KL that kl_coeff (its start) is adapted to hold, x2 above 1.5 kl_target,
                            # x0.5 below kl_target/1.5 (PPO's adaptive KL); null: kl_decay_steps' schedule
lr_scale: 1.0               # the learning rate times this for the first lr_scale_steps agent steps
lr_scale_steps: 0
hold_square_avg_steps: 0    # RMSProp's mean square held at its start value 1 for these agent
                            # steps: plain SGD at lr (an ablation that tests the optimizer's part)
square_avg_floor_steps: 0   # RMSProp's step divides by sqrt(max(ms, eps^(t/N)) + eps) for these N agent
                            # steps: its ceiling grows from lr to lr/sqrt(2 eps) over N steps instead of
                            # within the first ~20k, where it erases a transferred policy (optim.kind=tf)
demo_coeff: 0.0             # the demonstrators' actions' negative log-likelihood on the demonstration
                            # transitions of SIL's minibatches (DemoSupervisedLoss; DAPG's term); needs
                            # algo.sil.load_demos
demo_decay_steps: null      # demo_coeff annealed linearly to 0 over these agent steps; null: constant
probe:
  interval: null            # agent steps between head-start measurements (<run_dir>/head_start.csv:
                            # entropy, KL to the start policy, demo accuracy, per-learner update
                            # norms, RMSProp's step sizes); null: off. It slows the run
  states: 512               # demonstration states they are measured on
  updates: true             # also each learner's update norms per layer, which copies the
                            # parameters at every step; false: the policy's measurements and
                            # RMSProp's step sizes only, at no cost between rows
