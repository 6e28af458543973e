"""The global parameters shared by the learners: their optimizer, clipping and lock.

The A3C learner and the SIL learner (a thread of its own) both update the same
parameters through the same RMSProp, as in the paper. Gradients are computed with
``torch.autograd.grad`` into private tensors (so two threads never accumulate into
the same ``.grad``) and applied under the lock: clip to the global norm, one step.

An in-place step invalidates any autograd graph that saved the parameters, so a
learner either holds the lock from its forward pass to its step (the A3C
learner: its updates are short) or works on its own copy of the parameters,
synchronised from the global ones, and only hands in gradients (the SIL learner,
as the paper's thread-specific parameters: Algorithm 1, line 6).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import torch

from torchrl_saev.training.config import OptimConfig
from torchrl_saev.training.optim import (
    CompiledStep,
    clip_by_global_norm_,
    compiles_step,
    make_optimizer,
    optimizer_kind,
)


@dataclass
class StepRecord:
    """One optimizer step as an observer of :class:`SharedParameters` sees it: which
    learner made it (``"a3c"`` or ``"sil"``), the clipped gradients (``None`` for the
    parameters it was not given one for) and the measured change of every parameter, so
    that a frozen layer's zero change is observed, not assumed."""

    source: str
    grads: list[torch.Tensor | None]
    deltas: list[torch.Tensor]


class SharedParameters:
    """The paper's global parameters theta: the parameters every learner updates, their
    one optimizer, the gradient clipping and the lock that serialises steps.

    ``observers`` are called with a :class:`StepRecord` after each step (under the lock);
    with none, a step copies nothing. :meth:`train_only` restricts the steps to some
    parameters (``transfer.critic_warmup``).
    """

    def __init__(
        self,
        params: Iterable[torch.nn.Parameter],
        optimizer: torch.optim.Optimizer,
        max_grad_norm: float | None,
        step: Callable[[], object] | None = None,
    ):
        self.params = [p for p in params if p.requires_grad]
        self.optimizer = optimizer
        # checkpoints store it: one kind's state would be misread by the other
        self.optimizer_kind = optimizer_kind(optimizer)
        self._step = optimizer.step if step is None else step
        self.max_grad_norm = max_grad_norm
        self.lock = threading.RLock()
        self.updates = 0
        self.observers: list[Callable[[StepRecord], None]] = []
        self._trained: set[int] | None = None

    @classmethod
    def from_config(
        cls, params: Iterable[torch.nn.Parameter], cfg: OptimConfig
    ) -> SharedParameters:
        """The shared RMSProp of ``cfg.kind``, clipped at ``cfg.max_grad_norm``, its step
        compiled when ``cfg.compile_step`` allows."""
        params = [p for p in params if p.requires_grad]
        optimizer = make_optimizer(params, cfg)
        step = CompiledStep(optimizer) if compiles_step(params, cfg) else None
        return cls(params, optimizer, cfg.max_grad_norm, step)

    def apply(self, loss: torch.Tensor, source: str = "a3c") -> float:
        """Back-propagates ``loss`` (a graph on the global parameters, built under
        :attr:`lock`) and applies one clipped step; returns the gradient norm."""
        grads = torch.autograd.grad(loss, self.params, allow_unused=True)
        return self.apply_gradients(grads, source)

    def train_only(self, params: Iterable[torch.nn.Parameter] | None) -> None:
        """From now on, steps update only ``params`` (the others' gradients are dropped
        before clipping, and their RMSProp state is left as it is); ``None``: all."""
        with self.lock:
            self._trained = None if params is None else {id(p) for p in params}

    def sync_to(self, local_params: list[torch.nn.Parameter]) -> None:
        """Copies the global parameters into a learner's own copy of them."""
        with self.lock, torch.no_grad():
            for local, param in zip(local_params, self.params, strict=True):
                local.copy_(param)

    def apply_gradients(self, grads: list[torch.Tensor | None], source: str = "a3c") -> float:
        """One clipped optimizer step with ``grads`` (aligned with :attr:`params`) from the
        learner ``source``; returns the norm of the gradients it steps with, before clipping."""
        with self.lock:
            for param, grad in zip(self.params, grads, strict=True):
                trained = self._trained is None or id(param) in self._trained
                param.grad = grad if trained else None
            live = [p.grad for p in self.params if p.grad is not None]
            norm = clip_by_global_norm_(live, self.max_grad_norm) if live else torch.zeros(())
            before = [p.detach().clone() for p in self.params] if self.observers else None
            self._step()
            if before is not None:
                self._notify(source, before)
            for param in self.params:
                param.grad = None
            self.updates += 1
        return float(norm)

    def _notify(self, source: str, before: list[torch.Tensor]) -> None:
        grads = [p.grad for p in self.params]
        deltas = [p.detach() - old for p, old in zip(self.params, before, strict=True)]
        record = StepRecord(source, grads, deltas)
        for observer in self.observers:
            observer(record)
