"""Asynchronous updates of the one global network by several learners.

The A3C learner and the SIL learner (a thread of its own) both update the same
parameters through the same RMSProp, as in the paper. Each learner computes its
gradients with ``torch.autograd.grad`` into private tensors (so two threads never
accumulate into the same ``.grad``) and applies them under a short lock: clip to
the global norm, one optimizer step.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable

import torch


class GlobalNetwork:
    """Owns the shared parameters, their optimizer and the lock that serialises steps."""

    def __init__(
        self,
        params: Iterable[torch.nn.Parameter],
        optimizer: torch.optim.Optimizer,
        max_grad_norm: float | None,
    ):
        self.params = [p for p in params if p.requires_grad]
        self.optimizer = optimizer
        self.max_grad_norm = max_grad_norm
        self.lock = threading.Lock()
        self.updates = 0

    def apply(self, loss: torch.Tensor) -> float:
        """Back-propagates ``loss`` and applies one clipped step; returns the gradient norm."""
        grads = torch.autograd.grad(loss, self.params, allow_unused=True)
        with self.lock:
            for param, grad in zip(self.params, grads, strict=True):
                param.grad = grad
            live = [p for p in self.params if p.grad is not None]
            if self.max_grad_norm is not None:
                norm = torch.nn.utils.clip_grad_norm_(live, self.max_grad_norm)
            else:
                norm = torch.linalg.vector_norm(torch.stack([p.grad.norm() for p in live]))
            self.optimizer.step()
            for param in self.params:
                param.grad = None
            self.updates += 1
        return float(norm)
