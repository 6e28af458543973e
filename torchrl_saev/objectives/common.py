"""What the loss modules share."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase


def total_loss(losses: TensorDictBase) -> torch.Tensor:
    """The sum of every ``loss_*`` entry of a loss module's output, as TorchRL's trainers
    take it: a loss that adds a term is trained on it without its caller knowing its name."""
    terms = [value for key, value in losses.items() if key.startswith("loss_")]
    if not terms:
        raise KeyError(f"the loss module returned no loss_* entry, only {sorted(losses.keys())}")
    return sum(terms)
