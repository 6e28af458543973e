"""Losses of the paper, as TorchRL :class:`~torchrl.objectives.LossModule` s."""

from torchrl_saev.objectives.saev import SAEVLoss
from torchrl_saev.objectives.sil import SILLoss
from torchrl_saev.objectives.tba3c import TBA3CLoss, actor_critic_forward

__all__ = ["SAEVLoss", "SILLoss", "TBA3CLoss", "actor_critic_forward"]
