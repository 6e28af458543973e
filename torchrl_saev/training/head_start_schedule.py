"""What ``transfer.*`` changes over the first agent steps of a run (beyond the paper).

A transferred policy is erased within about 20,000 agent steps of A3CTB+SIL
(docs/results.md, "When it does not agree").
The schedule applies the options that protect it, and the ablations that test why it
goes, as functions of the agent step:

==========================  ==========================================================
``lr_scale``                ``lr_t = lr_annealed * s`` while ``t < lr_scale_steps``
``hold_square_avg_steps``   RMSProp's decay ``alpha = 1`` while ``t < N``: its mean
                            square keeps its start value 1 (TF1's), the step is
                            ``lr * g / sqrt(1 + eps)``, plain SGD
``square_avg_floor_steps``  while ``t < N`` RMSProp divides by ``sqrt(max(ms, f_t) + eps)``,
                            ``f_t = eps ** (t / N)``: its step's ceiling grows
                            geometrically from ``lr`` to ``lr / sqrt(2 eps)`` over N steps
``critic_warmup``           while ``t < N`` only the value head's parameters are updated
``kl_coeff``                ``c_t = c * max(0, 1 - t / kl_decay_steps)`` (constant when
                            ``kl_decay_steps`` is ``None``); with ``kl_target`` the loss
                            adapts it and the schedule leaves it alone
``demo_coeff``              the same schedule over ``demo_decay_steps`` for SIL's
                            supervised term on the demonstrations in D
==========================  ==========================================================

Each is off by default, so the paper's method is what runs unless one is set.
"""

from __future__ import annotations

from collections.abc import Iterable

import torch

from torchrl_saev.training.config import HeadStartConfig
from torchrl_saev.training.optim import set_square_avg_floor
from torchrl_saev.training.shared_parameters import SharedParameters


def _annealed(coeff: float, decay_steps: int | None, step: int) -> float:
    if decay_steps is None:
        return coeff
    return coeff * max(0.0, 1.0 - step / max(decay_steps, 1))


def kl_coeff_at(config: HeadStartConfig, step: int) -> float:
    """``kl_coeff`` annealed linearly to 0 over ``kl_decay_steps`` agent steps."""
    return _annealed(config.kl_coeff, config.kl_decay_steps, step)


def demo_coeff_at(config: HeadStartConfig, step: int) -> float:
    """``demo_coeff`` annealed linearly to 0 over ``demo_decay_steps`` agent steps."""
    return _annealed(config.demo_coeff, config.demo_decay_steps, step)


def lr_scale_at(config: HeadStartConfig, step: int) -> float:
    return config.lr_scale if step < config.lr_scale_steps else 1.0


def square_avg_floor_at(config: HeadStartConfig, step: int, eps: float) -> float | None:
    """RMSProp's mean-square floor at ``step``: ``eps ** (step / N)`` while
    ``step < N = square_avg_floor_steps``, from TF1's start value 1 down to ``eps``,
    where it no longer bounds the step; ``None`` (off) from then on."""
    steps = config.square_avg_floor_steps
    return eps ** (step / steps) if step < steps else None


class HeadStartSchedule:
    """Sets the shared optimizer and learners for agent step ``t`` (:meth:`apply`).

    Args:
        config: the ``transfer`` options.
        shared: the parameters every learner steps, with their RMSProp.
        value_head: the parameters the critic warm-up keeps training (fc3's).
        alpha: RMSProp's configured decay, restored when the mean square is let go.
        eps: RMSProp's epsilon, where the mean-square floor ends.
        kl_loss: the :class:`~torchrl_saev.objectives.TransferKLLoss` whose
            coefficient is annealed, if ``kl_coeff`` is set.
        demo_loss: the :class:`~torchrl_saev.objectives.DemoSupervisedLoss` whose
            coefficient is annealed, if ``demo_coeff`` is set.
    """

    def __init__(
        self,
        config: HeadStartConfig,
        shared: SharedParameters,
        value_head: Iterable[torch.nn.Parameter],
        alpha: float,
        kl_loss: torch.nn.Module | None = None,
        eps: float = 1e-5,
        demo_loss: torch.nn.Module | None = None,
    ):
        if config.kl_coeff and kl_loss is None:
            raise ValueError("transfer.kl_coeff is set but no TransferKLLoss was given")
        if config.demo_coeff and demo_loss is None:
            raise ValueError("transfer.demo_coeff is set but no DemoSupervisedLoss was given")
        self.config = config
        self.shared = shared
        self.value_head = list(value_head)
        self.alpha = alpha
        self.eps = eps
        self.kl_loss = kl_loss
        self.demo_loss = demo_loss

    def lr(self, annealed: float, step: int) -> float:
        """The learning rate at ``step``, from the annealed one."""
        return annealed * lr_scale_at(self.config, step)

    def apply(self, step: int) -> None:
        """Sets the RMSProp decay and floor, the trained parameters and the KL and
        demonstration coefficients of ``step``."""
        config = self.config
        held = step < config.hold_square_avg_steps
        for group in self.shared.optimizer.param_groups:
            group["alpha"] = 1.0 if held else self.alpha
        if config.square_avg_floor_steps:
            floor = square_avg_floor_at(config, step, self.eps)
            set_square_avg_floor(self.shared.optimizer, floor)
        self.shared.train_only(self.value_head if step < config.critic_warmup else None)
        if self.kl_loss is not None and config.kl_target is None:
            self.kl_loss.kl_coeff = kl_coeff_at(config, step)
        if self.demo_loss is not None:
            self.demo_loss.demo_coeff = demo_coeff_at(config, step)
