# [SL+V] as the authors' code pre-trained it (pretrain/network.py, classify_demo.py at tag
# A3C-ALA2019) instead of the paper's loss: the value term weighted 0.01 and one-sided,
# 0.5 max(V - G, 0)^2, so the value head is hardly trained:
#   python -m torchrl_saev.pretrain pretrain=sl_v_code
defaults:
  - sl_v
  - _self_

name: sl_v_code
label: "[SL+V] (code loss)"
value_weight: 0.01
value_loss: overestimate
