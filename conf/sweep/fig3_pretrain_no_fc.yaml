# @package _global_
# Figure 3: pre-training, transfer without fc2 and fc3 (conv1-3 and fc1 only; fc2/fc3 freshly
# initialised), then A3CTB+SIL with the demonstrations loaded into the SIL memory.
#   python -m torchrl_saev.train -m +exp=mspacman +sweep=fig3_pretrain_no_fc
# [AE] trains neither fc2 nor fc3, so the paper shows it only here: the cartesian product
# pretrain x {no_fc} is exactly the figure's five methods minus the baseline, which is the
# fig1_baselines run with algo=a3ctb_sil (report both sweep directories together).
# Pre-trained checkpoints are shared with fig2_pretrain_all (same pre-training config): the
# trainer's cache keys them by the pre-training config, not by the transfer.
hydra:
  sweeper:
    params:
      algo: a3ctb_sil
      algo.sil.load_demos: "true"
      pretrain: sl,sl_v,sl_v_ae,ae
      transfer: no_fc
      seed: 0,1,2
# a requeued (SLURM) or relaunched job continues from its own checkpoint; a fresh sweep
# directory has none, so a new sweep starts from scratch
resume: auto
