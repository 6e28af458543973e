"""The authors' optional reward shift ``r + c * sign(r)`` (c = 1.89 or 2.0 in their code)."""

from __future__ import annotations

import torch
from torchrl.envs import Transform


class RewardShift(Transform):
    """Adds ``shift * sign(r)`` to the reward; zero rewards stay zero."""

    def __init__(self, shift: float, reward_key: str = "reward"):
        super().__init__(in_keys=[reward_key], out_keys=[reward_key])
        self.shift = shift

    def _apply_transform(self, reward: torch.Tensor) -> torch.Tensor:
        return reward + self.shift * torch.sign(reward)
