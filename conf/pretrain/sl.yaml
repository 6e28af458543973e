# [SL]: cross-entropy on the human action (fc3 is not trained, so transfer 'all' keeps it fresh).
defaults:
  - _base
  - _self_

name: sl
label: "[SL]"
supervised: true
value: false
reconstruction: false
