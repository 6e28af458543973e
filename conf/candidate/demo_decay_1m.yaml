# @package _global_
# A supervised term on the demonstrations in D during RL (DemoSupervisedLoss on SIL's
# minibatches, DAPG's behaviour-cloning term), weight 1 (SIL's policy term's), decayed
# linearly over 1M agent steps; its share of each minibatch falls too as D fills.
transfer:
  demo_coeff: 1.0
  demo_decay_steps: 1_000_000
