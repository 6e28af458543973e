# @package _global_
# The paper's best method on Pong: [SL+V+AE] pre-training, all layers transferred,
# A3CTB+SIL with the demonstrations in D. `pretrain=none algo=a3c` is the baseline.
defaults:
  - override /algo: a3ctb_sil
  - override /pretrain: sl_v_ae
  - override /transfer: all

game: Pong
algo:
  sil:
    load_demos: true
