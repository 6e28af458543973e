# A3CTB plus the asynchronous self-imitation learner (raw rewards, h-transformed returns).
defaults:
  - _schema_sil  # torchrl_saev/settings/schema.py: SILAlgoSettings
  - _self_  # first: the composed algo keeps its key order (name .. clip_rewards, then sil);
            # _sil wins over this file, so set no sil value here
  - _sil

name: a3ctb_sil
label: A3CTB+SIL
transformed: true
clip_rewards: false
