"""The A3C learner: one update of the global network per actor's ``t_max`` segment."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDict, TensorDictBase

from torchrl_saev.models.precision import precision_autocast
from torchrl_saev.objectives.common import total_loss
from torchrl_saev.training.shared_parameters import SharedParameters


class A3CLearner:
    """Applies a :class:`~torchrl_saev.objectives.TBA3CLoss` (or any TorchRL loss module;
    the sum of its ``loss_*`` entries is minimised) segment by segment, plus the
    ``loss_*`` entries of ``extra_losses`` (e.g. a
    :class:`~torchrl_saev.objectives.TransferKLLoss`) on the same segment.

    A collector batch ``[num_actors, t_max]`` holds one segment per actor; each
    segment is its own update, as each of A3C's actor-learners would have made
    it, rather than one large synchronous (A2C) batch.

    ``precision="bf16"`` runs the losses' forward under bf16 autocast on ``device``
    (:mod:`torchrl_saev.models.precision`); the backward and the step are fp32's.
    """

    def __init__(
        self,
        loss_module: torch.nn.Module,
        shared: SharedParameters,
        extra_losses: Sequence[torch.nn.Module] = (),
        *,
        precision: str = "fp32",
        device: torch.device | str = "cpu",
    ):
        self.loss_module = loss_module
        self.shared = shared
        self.extra_losses = list(extra_losses)
        self.autocast = precision_autocast(precision, device)

    def update(self, segment: TensorDictBase) -> TensorDict:
        """One update from a single segment ``[t_max]``; returns the detached losses."""
        with self.shared.lock:  # no other learner may step while our graph is alive
            with self.autocast():
                losses = self.loss_module(segment)
                for extra in self.extra_losses:
                    losses.update(extra(segment))
            grad_norm = self.shared.apply(total_loss(losses))
        out = losses.detach()
        out["grad_norm"] = torch.tensor(grad_norm)
        return out

    def update_batch(self, batch: TensorDictBase) -> TensorDict:
        """One update per actor segment of ``batch`` (``[*actors, t_max]``); mean metrics."""
        segments = batch.reshape(-1, batch.shape[-1])
        metrics = [self.update(segments[i]) for i in range(segments.shape[0])]
        return torch.stack(metrics).mean()
