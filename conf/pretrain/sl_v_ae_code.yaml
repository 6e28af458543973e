# [SL+V+AE] with the value term of the authors' code: weight 0.005 instead of the paper's 1.0,
# on the overestimates only, 0.5 max(V - G, 0)^2 (pretrain/network.py at tag A3C-ALA2019):
#   python -m torchrl_saev.pretrain pretrain=sl_v_ae_code
defaults:
  - sl_v_ae
  - _self_

name: sl_v_ae_code
label: "[SL+V+AE] (code loss)"
value_weight: 0.005
value_loss: overestimate
