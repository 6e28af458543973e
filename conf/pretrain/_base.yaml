# Settings shared by every pre-training option (Table 2); each option file starts from these.
defaults:
  - _schema  # torchrl_saev/settings/schema.py: PretrainSettings
  - _self_

supervised_weight: 1.0
value_weight: 1.0
reconstruction_weight: 1.0
reconstruction_reduction: mean  # per sample, the mean over its 88x88x4 inputs (authors' code);
                                # sum: earlier versions of this library, 30,976x larger
value_loss: squared        # the paper: 0.5 (G - V)^2; overestimate: 0.5 max(V - G, 0)^2, only values
                           # above the return penalised (the authors' pre-training code)
l2: 1.0e-5                 # Table 2: on the weights of the trained layers (not biases, not the decoder)
lr: 5.0e-4                 # Adam (Table 2)
eps: 1.0e-5
betas: [0.9, 0.999]
updates: 50_000            # minibatch updates (Table 2)
batch_size: 32
holdout_episodes: []       # demo episode ids kept out of training; accuracy/losses reported on them
eval_interval: 1_000       # updates between held-out evaluations (and the final one)
log_interval: 100          # updates between training log lines
checkpoint_interval: 5_000 # updates between resumable checkpoints
checkpoint: null           # path of a pre-training checkpoint to reuse instead of training
cache_dir: null            # null: $TORCHRL_SAEV_CACHE/pretrain, else $XDG_CACHE_HOME (~/.cache)/torchrl_saev/pretrain
