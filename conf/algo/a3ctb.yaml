# A3C with the transformed Bellman operator h on raw rewards.
name: a3ctb
label: A3CTB
transformed: true
clip_rewards: false
sil:
  enabled: false
