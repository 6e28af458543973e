# @package _global_
# [SL+V], all layers, as the authors' code (gabrieledcjr/DeepRL, tag A3C-ALA2019) ran it
# where it differs from the paper's Table 2 and the notes (docs/results.md, "When it does
# not agree"): not the paper's method, a comparison beside it.
#   python -m torchrl_saev.train -m +sweep=evidence game=MsPacman +method=sl_v_code_all
defaults:
  - sl_v_all
  - override /pretrain: sl_v_code   # value term 0.01 * 0.5 max(V - G, 0)^2
  - _self_

pretrain:
  label: "[SL+V], the authors' code"
algo:
  sil:
    value_coeff: 0.01     # prepare_sil_loss(critic_lr=0.01); Table 2: 0.5
    minibatches: 1        # one batch of 512 per SIL step; Table 2: M = 4
    min_count: 64         # the normaliser is at least batch_size // 8
loss:
  reward_shift: 1.89      # r + 1.89 sign(r) with the transformed Bellman operator
