"""The shared RMSProp of A3C and its linear learning-rate annealing.

``optim.kind`` picks the RMSProp: ``tf`` is the authors' ``tf.train.RMSPropOptimizer``
(:class:`~torchrl_saev.optim.RMSpropTF`), ``torch`` is ``torch.optim.RMSprop``, which
earlier versions used. They are not interchangeable: torch's mean square starts at 0
instead of 1 and adds eps outside the square root instead of inside, so with A3C's
clipped gradients (mostly far below ``sqrt(eps)``) its steps are 10-100x larger and
its first one moves every weight by lr to 10 lr, wiping out transferred layers.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import torch

from torchrl_saev.compiled import CompiledFunction
from torchrl_saev.optim import RMSpropTF
from torchrl_saev.training.config import OPTIMIZER_KINDS, OptimConfig

log = logging.getLogger(__name__)

OPTIMIZERS: dict[str, type[torch.optim.Optimizer]] = dict(
    zip(OPTIMIZER_KINDS, (RMSpropTF, torch.optim.RMSprop), strict=True)
)


def compiles_step(params: Sequence[torch.nn.Parameter], cfg: OptimConfig) -> bool:
    """Whether the optimizer step is fused with ``torch.compile`` (``optim.compile_step``).

    A3C steps the optimizer after every 20-sample segment, and on the CPU its
    unfused update of fc1's 4M weights cost as much as a third of the update
    (measured here: 7.1 ms eager, 1.3 ms compiled, 2 threads). On an accelerator
    the eager step is cheap, so only CPU parameters are compiled.
    """
    return bool(cfg.compile_step) and all(p.device.type == "cpu" for p in params)


def make_optimizer(params: Sequence[torch.nn.Parameter], cfg: OptimConfig) -> torch.optim.Optimizer:
    """The RMSProp ``optim.kind`` names, with the paper's Table 2 settings (``cfg`` is
    the ``optim`` config group).

    With a compiled step the learning rate is a tensor, so annealing it changes a value
    instead of triggering a recompilation.
    """
    if cfg.kind not in OPTIMIZERS:
        raise ValueError(f"optim.kind={cfg.kind!r} is not one of {sorted(OPTIMIZERS)}")
    params = list(params)
    lr = torch.tensor(cfg.lr) if compiles_step(params, cfg) else cfg.lr
    return OPTIMIZERS[cfg.kind](params, lr=lr, alpha=cfg.alpha, eps=cfg.eps, momentum=cfg.momentum)


def optimizer_kind(optimizer: torch.optim.Optimizer) -> str:
    """The ``optim.kind`` of ``optimizer``, or its class name if it is neither kind."""
    for kind, cls in OPTIMIZERS.items():
        if type(optimizer) is cls:
            return kind
    return type(optimizer).__qualname__


def clip_by_global_norm_(grads: Sequence[torch.Tensor], clip_norm: float | None) -> torch.Tensor:
    """Scales ``grads`` in place as the authors' ``tf.clip_by_global_norm`` does,
    ``g * c / max(n, c)`` with ``n`` their global norm, and returns ``n`` (``clip_norm``
    ``None``: only the norm). torch's ``clip_grad_norm_`` divides by ``n + 1e-6`` instead.
    """
    grads = list(grads)
    norm = torch.linalg.vector_norm(torch.stack(torch._foreach_norm(grads)))
    if clip_norm is not None:
        torch._foreach_mul_(grads, clip_norm / torch.clamp(norm, min=clip_norm))
    return norm


class CompiledStep(CompiledFunction):
    """``optimizer.step`` compiled by ``torch.compile``, falling back to eager when the
    compiler is unavailable (e.g. no C++ compiler on the machine).

    The clipping stays outside it. Measured here on the 88x88 network (1 thread, quiet,
    warm / cold caches; ``benchmarks/learner_parts.py``): the eager
    :func:`clip_by_global_norm_` then this step 2.41 / 2.94 ms, torch's ``clip_grad_norm_``
    then this step 2.53 / 3.01 ms, both compiled as one graph 2.20 / 2.39 ms. The fused
    graph would save 1-2% of a 29 ms learner update, less than the full loop's run-to-run
    spread, for a second compiled path to keep equal to this one.
    """

    def __init__(self, optimizer: torch.optim.Optimizer):
        super().__init__(optimizer.step, "the optimizer step")
        self.optimizer = optimizer


def annealed_lr(initial: float, step: int, total_steps: int, anneal: bool = True) -> float:
    """``initial * (1 - step / total_steps)``, floored at 0; constant when ``anneal`` is off."""
    if not anneal:
        return initial
    return initial * max(0.0, 1.0 - step / max(total_steps, 1))


def set_lr(optimizer: torch.optim.Optimizer, lr: float) -> None:
    for group in optimizer.param_groups:
        if isinstance(group["lr"], torch.Tensor):
            group["lr"].fill_(lr)
            continue
        group["lr"] = lr


def set_square_avg_floor(optimizer: torch.optim.Optimizer, floor: float | None) -> None:
    """Sets :class:`~torchrl_saev.optim.RMSpropTF`'s ``square_avg_floor`` (``None``: off);
    a floor already set is changed in place, so a compiled step is not recompiled."""
    for group in optimizer.param_groups:
        if floor is None:
            group["square_avg_floor"] = None
        elif isinstance(group.get("square_avg_floor"), torch.Tensor):
            group["square_avg_floor"].fill_(floor)
        else:
            group["square_avg_floor"] = torch.tensor(float(floor))
