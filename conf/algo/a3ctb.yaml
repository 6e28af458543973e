# A3C with the transformed Bellman operator h on raw rewards.
defaults:
  - _schema  # torchrl_saev/settings/schema.py: AlgoSettings
  - _self_

name: a3ctb
label: A3CTB
transformed: true
clip_rewards: false
sil:
  enabled: false
