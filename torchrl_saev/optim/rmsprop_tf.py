r"""RMSProp as TensorFlow 1's ``tf.train.RMSPropOptimizer`` computes it.

The paper's authors train with ``tf.train.RMSPropOptimizer(decay=0.99,
epsilon=1e-5, momentum=0, centered=False)``; ``torch.optim.RMSprop`` with the same
numbers is a different optimizer (pytorch/pytorch#23796)::

                 TensorFlow 1 (this module)             torch.optim.RMSprop
    mean square  ms_0 = 1                               v_0 = 0
                 ms <- a ms + (1 - a) g^2               v <- a v + (1 - a) g^2
    step         theta <- theta - lr g / sqrt(ms + eps) theta <- theta - lr g / (sqrt(v) + eps)
    momentum mu  mom <- mu mom + lr g / sqrt(ms + eps)  b <- mu b + g / (sqrt(v) + eps)
                 theta <- theta - mom                   theta <- theta - lr b

Why it matters: A3C clips its gradients to a global norm of 0.5, which leaves most
entries of ``g`` far below ``sqrt(eps)`` (3e-3 at eps 1e-5). Once the mean square
has decayed to the order of ``g^2`` (a few hundred steps), TensorFlow's step is
about ``lr g / sqrt(eps)`` while torch's is about ``lr g / |g|``, 10-100x larger.
Before that the gap is wider still: torch's first step, ``lr g / (0.1 |g| + eps)``,
moves every weight by lr to 10 lr whatever its gradient, which wipes out the
layers transferred from pre-training, where TensorFlow's first step,
``lr g / sqrt(0.99 + 0.01 g^2 + eps)``, is about ``lr |g|``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import torch
from torch import Tensor

__all__ = ["RMSpropTF"]


class RMSpropTF(torch.optim.Optimizer):
    r"""RMSProp with TensorFlow 1's semantics (see the module docstring).

    Args:
        params: the parameters (or parameter groups) to optimise.
        lr: the learning rate; a 0-dim tensor can be annealed in place (``fill_``)
            without recompiling a ``torch.compile``-d :meth:`step`.
        alpha: the decay of the mean square (TensorFlow's ``decay``).
        eps: added to the mean square inside the square root (TensorFlow's ``epsilon``).
        momentum: TensorFlow's ``momentum``; its buffer accumulates ``lr``-scaled steps.
        square_avg_floor: beyond TensorFlow, ``None`` (off) or a floor ``f`` under the
            mean square in the step's denominator, ``lr g / sqrt(max(ms, f) + eps)``: the
            step's size is at most ``lr / sqrt(f + eps)`` while the mean square itself
            evolves as without it. A 0-dim tensor can be changed in place (``fill_``)
            without recompiling a compiled :meth:`step`. ``transfer.square_avg_floor_steps``
            lowers it from 1 over a run's first agent steps (the head-start schedule).

    The state of each parameter is ``square_avg`` (starting at ones),
    ``momentum_buffer`` (starting at zeros, only when ``momentum > 0``) and ``step``.

    Example (the first step of each optimizer for the gradients 1e-3 and -1)::

        >>> import torch
        >>> from torchrl_saev.optim import RMSpropTF
        >>> def first_step(make_optimizer):
        ...     w = torch.nn.Parameter(torch.zeros(2))
        ...     optimizer = make_optimizer([w])
        ...     w.grad = torch.tensor([1e-3, -1.0])
        ...     optimizer.step()
        ...     return [f"{x:.2e}" for x in w.tolist()]
        >>> first_step(lambda p: RMSpropTF(p, lr=0.1, alpha=0.99, eps=1e-5))
        ['-1.01e-04', '1.00e-01']
        >>> first_step(lambda p: torch.optim.RMSprop(p, lr=0.1, alpha=0.99, eps=1e-5))
        ['-9.09e-01', '1.00e+00']
    """

    def __init__(
        self,
        params: Iterable[Tensor] | Iterable[dict[str, Any]],
        lr: float | Tensor,
        alpha: float = 0.99,
        eps: float = 1e-5,
        momentum: float = 0.0,
        square_avg_floor: float | Tensor | None = None,
    ):
        if isinstance(lr, Tensor) and lr.numel() != 1:
            raise ValueError(f"a tensor lr must have one element, got shape {tuple(lr.shape)}")
        if not 0.0 <= float(lr):
            raise ValueError(f"invalid learning rate: {float(lr)}")
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"invalid alpha (decay), must be in [0, 1]: {alpha}")
        if not 0.0 <= eps:
            raise ValueError(f"invalid eps: {eps}")
        if not 0.0 <= momentum:
            raise ValueError(f"invalid momentum: {momentum}")
        if square_avg_floor is not None and not 0.0 <= float(square_avg_floor):
            raise ValueError(f"invalid square_avg_floor: {float(square_avg_floor)}")
        defaults = dict(
            lr=lr, alpha=alpha, eps=eps, momentum=momentum, square_avg_floor=square_avg_floor
        )
        super().__init__(params, defaults)

    def __setstate__(self, state: dict[str, Any]) -> None:
        super().__setstate__(state)
        for group in self.param_groups:
            # a state saved before the option existed
            group.setdefault("square_avg_floor", None)

    def _init_group(
        self,
        group: dict[str, Any],
        params: list[Tensor],
        grads: list[Tensor],
        square_avgs: list[Tensor],
        momentum_buffers: list[Tensor],
        steps: list[Tensor],
    ) -> None:
        # The name and signature follow torch's optimizers: torch.compile runs a
        # method called ``_init_group`` in Python instead of tracing it, so the
        # lazy creation of the state stays out of the compiled graph.
        for p in group["params"]:
            if p.grad is None:
                continue
            if p.grad.is_sparse:
                raise RuntimeError("RMSpropTF does not support sparse gradients")
            state = self.state[p]
            # Each key on its own: a state loaded from a run without momentum
            # still gains its buffer here.
            if "step" not in state:
                state["step"] = torch.zeros((), dtype=torch.float32)
            if "square_avg" not in state:
                state["square_avg"] = torch.ones_like(p, memory_format=torch.preserve_format)
            if group["momentum"] > 0 and "momentum_buffer" not in state:
                state["momentum_buffer"] = torch.zeros_like(p, memory_format=torch.preserve_format)
            params.append(p)
            grads.append(p.grad)
            square_avgs.append(state["square_avg"])
            steps.append(state["step"])
            if group["momentum"] > 0:
                momentum_buffers.append(state["momentum_buffer"])

    @torch.no_grad()
    def step(self, closure: Callable[[], float] | None = None) -> float | None:
        """One update of every parameter that has a gradient; returns ``closure()``."""
        loss = None
        if closure is not None:
            with torch.enable_grad():
                loss = closure()
        for group in self.param_groups:
            params: list[Tensor] = []
            grads: list[Tensor] = []
            square_avgs: list[Tensor] = []
            momentum_buffers: list[Tensor] = []
            steps: list[Tensor] = []
            self._init_group(group, params, grads, square_avgs, momentum_buffers, steps)
            if params:
                _multi_tensor_rmsprop_tf(
                    params,
                    grads,
                    square_avgs,
                    momentum_buffers,
                    steps,
                    lr=group["lr"],
                    alpha=group["alpha"],
                    eps=group["eps"],
                    momentum=group["momentum"],
                    square_avg_floor=group["square_avg_floor"],
                )
        return loss


def _multi_tensor_rmsprop_tf(
    params: list[Tensor],
    grads: list[Tensor],
    square_avgs: list[Tensor],
    momentum_buffers: list[Tensor],
    steps: list[Tensor],
    *,
    lr: float | Tensor,
    alpha: float,
    eps: float,
    momentum: float,
    square_avg_floor: float | Tensor | None = None,
) -> None:
    lists = [params, grads, square_avgs, steps]
    if momentum > 0:
        lists.append(momentum_buffers)
    # foreach kernels take tensors of one device and dtype at a time
    grouped = torch.optim.Optimizer._group_tensors_by_device_and_dtype(lists)  # type: ignore[arg-type]
    for tensors, _ in grouped.values():
        group_params, group_grads, group_square_avgs, group_steps = tensors[:4]
        torch._foreach_add_(group_steps, 1)
        torch._foreach_mul_(group_square_avgs, alpha)
        torch._foreach_addcmul_(group_square_avgs, group_grads, group_grads, value=1 - alpha)
        if square_avg_floor is None:
            denominators = torch._foreach_add(group_square_avgs, eps)
        else:
            # one op per tensor: a foreach op would read a tensor floor with .item(),
            # which torch.compile cannot trace
            floor = torch.as_tensor(square_avg_floor, device=group_square_avgs[0].device)
            denominators = [torch.maximum(s, floor) + eps for s in group_square_avgs]
        torch._foreach_sqrt_(denominators)
        if isinstance(lr, Tensor):
            # a tensor as a foreach op's scalar ``value`` is read with .item(), which
            # torch.compile cannot trace: the tensor lr scales the gradients instead
            scaled_grads, scale = torch._foreach_mul(group_grads, lr.squeeze()), 1.0
        else:
            scaled_grads, scale = group_grads, lr
        if momentum > 0:
            group_momentum = tensors[4]
            torch._foreach_mul_(group_momentum, momentum)
            torch._foreach_addcdiv_(group_momentum, scaled_grads, denominators, value=scale)
            torch._foreach_sub_(group_params, group_momentum)
        else:
            torch._foreach_addcdiv_(group_params, scaled_grads, denominators, value=-scale)
