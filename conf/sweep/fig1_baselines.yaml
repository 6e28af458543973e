# @package _global_
# Figure 1: the baselines without pre-training, 3 seeds each.
#   python -m torchrl_saev.train -m +exp=mspacman +sweep=fig1_baselines
# Fewer seeds or steps from the command line (it wins over these params):
#   ... +sweep=fig1_baselines seed=0,1 total_steps=10_000_000
hydra:
  sweeper:
    params:
      algo: a3c,a3ctb,a3c_sil,a3ctb_sil
      pretrain: none
      # without pre-training D starts empty (exp/mspacman.yaml turns load_demos on); "++"
      # because a3c/a3ctb have no SIL options to override
      ++algo.sil.load_demos: "false"
      seed: 0,1,2
# a requeued (SLURM) or relaunched job continues from its own checkpoint; a fresh sweep
# directory has none, so a new sweep starts from scratch
resume: auto
