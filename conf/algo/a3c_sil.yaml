# A3C plus the asynchronous self-imitation learner (clipped rewards, plain returns).
defaults:
  - _schema_sil  # torchrl_saev/settings/schema.py: SILAlgoSettings
  - _self_  # first: the composed algo keeps its key order (name .. clip_rewards, then sil);
            # _sil wins over this file, so set no sil value here
  - _sil

name: a3c_sil
label: A3C+SIL
transformed: false
clip_rewards: true
