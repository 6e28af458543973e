# Plain A3C: clipped rewards, untransformed targets.
name: a3c
label: A3C
transformed: false
clip_rewards: true
sil:
  enabled: false
