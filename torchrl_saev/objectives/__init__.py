"""Losses of the paper, as TorchRL :class:`~torchrl.objectives.LossModule` s, and the
transformed Bellman target as a TorchRL value estimator."""

from torchrl_saev.objectives.common import actor_critic_forward, state_value_network
from torchrl_saev.objectives.demo_supervised import DemoSupervisedLoss
from torchrl_saev.objectives.saev import SAEVLoss
from torchrl_saev.objectives.sil import SILLoss
from torchrl_saev.objectives.tba3c import TBA3CLoss
from torchrl_saev.objectives.transfer_kl import TransferKLLoss
from torchrl_saev.objectives.transformed_bellman import TransformedBellmanEstimator

__all__ = [
    "DemoSupervisedLoss",
    "SAEVLoss",
    "SILLoss",
    "TBA3CLoss",
    "TransferKLLoss",
    "TransformedBellmanEstimator",
    "actor_critic_forward",
    "state_value_network",
]
