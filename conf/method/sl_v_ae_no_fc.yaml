# @package _global_
# [SL+V+AE] pre-training, conv1-3 and fc1 transferred, fc2 and fc3 fresh, then A3CTB+SIL
# with the demonstrations in D (the paper's method).
defaults:
  - override /algo: a3ctb_sil
  - override /pretrain: sl_v_ae
  - override /transfer: no_fc

algo:
  sil:
    load_demos: true
