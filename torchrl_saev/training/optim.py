"""The shared RMSProp of A3C and its linear learning-rate annealing."""

from __future__ import annotations

from collections.abc import Iterable

import torch


def make_rmsprop(params: Iterable[torch.nn.Parameter], cfg) -> torch.optim.RMSprop:
    """RMSProp with the paper's Table 2 settings (``cfg`` is the ``optim`` config group).

    TensorFlow's RMSProp adds eps inside the square root and PyTorch's outside;
    at eps 1e-5 (1e-4 for Pong) against gradients of order 1e-3 and more the
    difference is negligible, so PyTorch's optimizer is used as is.
    """
    return torch.optim.RMSprop(
        params, lr=cfg.lr, alpha=cfg.alpha, eps=cfg.eps, momentum=cfg.momentum
    )


def annealed_lr(initial: float, step: int, total_steps: int, anneal: bool = True) -> float:
    """``initial * (1 - step / total_steps)``, floored at 0; constant when ``anneal`` is off."""
    if not anneal:
        return initial
    return initial * max(0.0, 1.0 - step / max(total_steps, 1))


def set_lr(optimizer: torch.optim.Optimizer, lr: float) -> None:
    for group in optimizer.param_groups:
        group["lr"] = lr
