# @package _global_
# A3CTB+SIL, no pre-training, the human demonstrations in D. Not in the paper: beside the
# baseline and the pre-trained runs it separates what pre-training gives from what the
# demonstrations in D give.
defaults:
  - override /algo: a3ctb_sil
  - override /pretrain: none

algo:
  sil:
    load_demos: true
