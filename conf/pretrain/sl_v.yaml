# [SL+V]: cross-entropy weighted by (G - V)+ plus the value loss 0.5 (G - V)^2.
defaults:
  - _base
  - _self_

name: sl_v
label: "[SL+V]"
supervised: true
value: true
reconstruction: false
value_weight: 1.0          # paper: 1.0; the authors' code: 0.01 on the overestimates only
                           # (pretrain=sl_v_code); IMPLEMENTATION_NOTES.md says 0.5
