# @package _global_
# Figure 2: pre-training, all layers transferred (conv1-3, fc1, fc2, and fc3 when the value
# head was trained), then A3CTB+SIL with the demonstrations loaded into the SIL memory.
#   python -m torchrl_saev.train -m +exp=mspacman +sweep=fig2_pretrain_all
# The baseline curve of the figure (A3CTB+SIL, no pre-training) is the fig1_baselines run
# with algo=a3ctb_sil; report both sweep directories together.
# Each (pre-training, game, seed) is pre-trained once and its checkpoint reused by every run
# that shares it (the trainer caches it keyed by the pre-training config).
hydra:
  sweeper:
    params:
      algo: a3ctb_sil
      algo.sil.load_demos: "true"
      pretrain: sl,sl_v,sl_v_ae
      transfer: all
      seed: 0,1,2
# a requeued (SLURM) or relaunched job continues from its own checkpoint; a fresh sweep
# directory has none, so a new sweep starts from scratch
resume: auto
