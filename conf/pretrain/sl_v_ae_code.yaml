# [SL+V+AE] with the value weight of the authors' code (0.005) instead of the paper's 1.0:
#   python -m torchrl_saev.pretrain pretrain=sl_v_ae_code
defaults:
  - sl_v_ae
  - _self_

name: sl_v_ae_code
label: "[SL+V+AE] (code weights)"
value_weight: 0.005
