# Plain A3C: clipped rewards, untransformed targets.
defaults:
  - _schema  # torchrl_saev/settings/schema.py: AlgoSettings
  - _self_

name: a3c
label: A3C
transformed: false
clip_rewards: true
sil:
  enabled: false
