# The self-imitation learner's settings, shared by a3c_sil and a3ctb_sil (each starts from these).
sil:
  enabled: true
  capacity: 1_000_000       # replay D size (Table 2)
  batch_size: 512           # the authors' code
  minibatches: 4            # M (Table 2)
  min_size: 2048            # start once D holds this many transitions
  value_coeff: 0.5          # beta_sil (Table 2); the authors' code: 0.01 (IMPLEMENTATION_NOTES.md: 0.1)
  min_count: 1
  advantage_clip: null      # original SIL code variants, off by default
  max_nlogp: null
  entropy_coeff: 0.0
  prioritized: false        # TorchRL PrioritizedSampler (alpha 0.6, beta 0.4) when true
  alpha: 0.6
  beta: 0.4
  mode: async               # async: a thread beside the A3C learner (paper); interleaved: deterministic
  rounds_per_update: 0.05   # interleaved mode: SIL rounds per A3C update
  max_sample_ratio: null    # cap on SIL samples per A3C sample (null: none)
  load_demos: false         # put the human demonstrations into D before the first update
