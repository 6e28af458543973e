# No pre-training: the A3C network starts from its fresh initialisation. The other keys are
# those of every pretrain option, so that `pretrain=none,sl pretrain.updates=...` sweeps compose.
defaults:
  - _base
  - _self_

name: none
label: null
supervised: false
value: false
reconstruction: false
