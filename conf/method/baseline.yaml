# @package _global_
# A3CTB+SIL, no pre-training, D starts empty: the paper's baseline in Figures 2 and 3.
defaults:
  - override /algo: a3ctb_sil
  - override /pretrain: none

algo:
  sil:
    load_demos: false
