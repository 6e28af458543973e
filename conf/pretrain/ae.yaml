# [AE]: reconstruction only; trains conv1-3, fc1 and the decoder (fc2/fc3 stay fresh).
defaults:
  - _base
  - _self_

name: ae
label: "[AE]"
supervised: false
value: false
reconstruction: true
