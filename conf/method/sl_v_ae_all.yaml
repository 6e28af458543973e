# @package _global_
# [SL+V+AE] pre-training, all layers transferred (conv1-3, fc1, fc2, and fc3 when the
# value head was trained), then A3CTB+SIL with the demonstrations in D (the paper's
# method).
defaults:
  - override /algo: a3ctb_sil
  - override /pretrain: sl_v_ae
  - override /transfer: all

algo:
  sil:
    load_demos: true
