# [SL+V]: cross-entropy weighted by (G - V)+ plus the value loss 0.5 (G - V)^2.
defaults:
  - _base
  - _self_

name: sl_v
label: "[SL+V]"
supervised: true
value: true
reconstruction: false
value_weight: 1.0          # paper: 1.0; the authors' code: 0.5 (pretrain.value_weight=0.5)
