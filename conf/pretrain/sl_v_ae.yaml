# [SL+V+AE]: [SL+V] plus the autoencoder loss (the paper's eq. 7, Figure 4).
defaults:
  - _base
  - _self_

name: sl_v_ae
label: "[SL+V+AE]"
supervised: true
value: true
reconstruction: true
value_weight: 1.0          # paper: 1.0; the authors' code: 0.005 (pretrain=sl_v_ae_code)
