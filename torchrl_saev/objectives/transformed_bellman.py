"""The n-step return of A3C with the transformed Bellman operator, as a TorchRL value estimator."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torchrl.modules import ValueTransform
from torchrl.objectives.value import ValueEstimatorBase

from torchrl_saev.compiled import CompiledFunction
from torchrl_saev.functional import transformed_nstep_return
from torchrl_saev.objectives.common import require_keys


def bootstrap_steps(done: torch.Tensor, terminated: torch.Tensor) -> torch.Tensor:
    """``[*B, T]``: the steps whose next-state value a target uses, the last of each row
    and truncations (``done`` but not ``terminated``); never after a terminal."""
    needed = done.squeeze(-1).clone()
    needed[..., -1] = True
    return needed & ~terminated.squeeze(-1)


class TransformedBellmanEstimator(ValueEstimatorBase):
    r"""A3C's n-step targets of a ``[*B, T]`` segment, with the transformed Bellman operator.

    Backwards over each row of the segment (time is the last batch dimension,
    as TorchRL's collectors lay it out):

    .. math::
        R_t = h\big(r_t + \gamma\, h^{-1}(R_{t+1})\big), \qquad
        R_T = V(s_T),

    where the future restarts from 0 after a terminal step and from
    :math:`V(s_{t+1})` after a truncation (``done`` but not ``terminated``)
    inside the segment; :math:`h` is ``value_transform`` (Pohlen et al. 2018,
    the paper's equation 3), the identity when ``None``, which gives the plain
    A3C n-step return (TorchRL's TD(1) estimate). With a transform the value
    network predicts values in :math:`h`-space, and so are the targets.
    :func:`~torchrl_saev.functional.transformed_nstep_return` is the functional form.

    ``forward`` writes, as TorchRL's estimators do, the targets under
    ``value_target``, the value :math:`V(s_t)` under ``value`` and
    :math:`R_t - V(s_t)` under ``advantage``, all detached, so that TorchRL's
    :class:`~torchrl.objectives.A2CLoss` or :class:`~torchrl.objectives.ClipPPOLoss`
    train in :math:`h`-space with it. :meth:`value_estimate` computes the
    targets only (no :math:`V(s_t)`), for a loss that evaluates the critic itself
    (:class:`~torchrl_saev.objectives.TBA3CLoss`).

    Next-state values are computed only where a target uses them: at the last
    step of each row and at truncated steps, never after a terminal. Without
    truncations that is one next-state forward per row instead of ``T``, which
    matters when a learner runs this ~25 times a second on CPU.

    Keys (``set_keys``, TorchRL's :class:`~torchrl.objectives.value.ValueEstimatorBase`
    names) read: ``("next", reward)``, ``("next", done)``, ``("next", terminated)``,
    each shaped ``[*B, T, 1]``, the value network's inputs (at the root, and under
    ``"next"``). Written: ``advantage``, ``value_target``, ``value``.
    ``steps_to_next_obs`` and ``sample_log_prob`` are accepted, for the losses
    that forward them, and not read.

    Keyword Args:
        gamma: discount factor :math:`\gamma`, in ``[0, 1]``.
        value_network: maps a state's entries to its value (``value`` key). A
            critic that reads the actor's features needs the actor run first:
            pass :func:`~torchrl_saev.objectives.common.state_value_network`
            ``(actor, critic)``. ``None`` reads the values from the input
            (``value`` and ``("next", value)``), as TorchRL's estimators do.
        value_transform: :math:`h`, e.g.
            :func:`~torchrl_saev.functional.paper_value_transform` or any
            :class:`~torchrl.modules.ValueTransform`; ``None`` for the identity.
        device: where the ``gamma`` buffer lives (as TorchRL's estimators).
        compile: run the backward recursion through ``torch.compile`` (eager if that
            fails). Its ``T`` steps of a few tiny ops each cost 1.6 ms per 20-step
            segment eagerly and 0.03 ms compiled (one thread, with h), with the same
            values; worth it in a learner that runs it ~25 times a second, not for a
            few calls (the first call compiles, for seconds).

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torch import nn
        >>> from torchrl.modules import ValueOperator
        >>> from torchrl_saev.functional import paper_value_transform
        >>> from torchrl_saev.objectives import TransformedBellmanEstimator
        >>> critic = ValueOperator(nn.Linear(4, 1), in_keys=["observation"])
        >>> estimator = TransformedBellmanEstimator(
        ...     gamma=0.99, value_network=critic, value_transform=paper_value_transform())
        >>> batch = [2, 5]  # two rows of 5 steps
        >>> data = TensorDict({
        ...     "observation": torch.randn(*batch, 4),
        ...     ("next", "observation"): torch.randn(*batch, 4),
        ...     ("next", "reward"): torch.randn(*batch, 1),
        ...     ("next", "done"): torch.zeros(*batch, 1, dtype=torch.bool),
        ...     ("next", "terminated"): torch.zeros(*batch, 1, dtype=torch.bool),
        ... }, batch)
        >>> data = estimator(data)
        >>> data["advantage"].shape, data["value_target"].requires_grad
        (torch.Size([2, 5, 1]), False)
        >>> torch.testing.assert_close(
        ...     data["advantage"], data["value_target"] - data["state_value"])
    """

    def __init__(
        self,
        *,
        gamma: float | torch.Tensor = 0.99,
        value_network: TensorDictModuleBase | None,
        value_transform: ValueTransform | None = None,
        device: torch.device | None = None,
        compile: bool = False,
    ) -> None:
        if not 0.0 <= float(gamma) <= 1.0:
            raise ValueError(f"{type(self).__name__}: gamma must be in [0, 1], got {gamma}")
        super().__init__(value_network=value_network, device=device)
        self.register_buffer("gamma", torch.as_tensor(float(gamma), device=self._device))
        self.value_transform = value_transform
        self._returns = (
            CompiledFunction(transformed_nstep_return, "the transformed n-step return")
            if compile
            else transformed_nstep_return
        )

    @property
    def in_keys(self) -> list[NestedKey]:
        keys = self.tensor_keys
        if self.value_network is None:
            state = [keys.value]
        else:
            state = list(self.value_network.in_keys)
        return list(
            dict.fromkeys(
                [
                    *state,
                    ("next", keys.reward),
                    ("next", keys.done),
                    ("next", keys.terminated),
                    *[("next", key) for key in state],
                ]
            )
        )

    @torch.no_grad()
    def forward(
        self,
        tensordict: TensorDictBase,
        *,
        params: TensorDictBase | None = None,
        target_params: TensorDictBase | None = None,
    ) -> TensorDictBase:
        """Writes ``value_target``, ``value`` and ``advantage`` (detached) into
        ``tensordict`` and returns it.

        Args:
            tensordict: a ``[*B, T]`` segment (see the class docstring).

        Keyword Args:
            params: parameters of a functional value network (TorchRL's losses
                pass them), used for :math:`V(s_t)`, and for the next states when
                ``target_params`` is ``None``.
            target_params: parameters for the next-state values.
        """
        if params is not None:
            params = params.detach()
            if target_params is None:
                target_params = params.clone(False)
        keys = self.tensor_keys
        target = self.value_estimate(tensordict, target_params=target_params)
        if self.value_network is None:
            value = tensordict.get(keys.value)
        else:
            value = self._value(tensordict, params, "value network")
        if value.shape != target.shape:
            raise ValueError(
                f"{type(self).__name__}: the value {keys.value!r} is shaped "
                f"{tuple(value.shape)}, expected {tuple(target.shape)} like the reward"
            )
        tensordict.set(keys.value, value)
        tensordict.set(keys.advantage, target - value)
        tensordict.set(keys.value_target, target)
        return tensordict

    @torch.no_grad()
    def value_estimate(
        self,
        tensordict: TensorDictBase,
        target_params: TensorDictBase | None = None,
        next_value: torch.Tensor | None = None,
        **kwargs,
    ) -> torch.Tensor:
        """The ``[*B, T, 1]`` targets :math:`R_t`, without :math:`V(s_t)`.

        Args:
            tensordict: a ``[*B, T]`` segment (see the class docstring).
            target_params: parameters of a functional value network for the
                next-state values.
            next_value: ``[*B, T, 1]`` values :math:`V(s_{t+1})`, in
                :math:`h`-space, instead of computing them; only those at the
                last step and at truncations are used.
        """
        if tensordict.batch_dims < 1:
            raise ValueError(
                f"{type(self).__name__}: the input tensordict needs a time dimension "
                f"(batch [*B, T]), got batch_size {tuple(tensordict.batch_size)}"
            )
        keys = self.tensor_keys
        reward = self._next_entry(tensordict, keys.reward)
        done = self._next_entry(tensordict, keys.done).bool()
        terminated = self._next_entry(tensordict, keys.terminated).bool()
        if next_value is None and self.value_network is None:
            next_value = self._next_entry(tensordict, keys.value)
        if next_value is None:
            next_value = self._bootstrap_value(tensordict, done, terminated, target_params)
        return self._returns(
            reward,
            done,
            next_value,
            gamma=self.gamma,
            value_transform=self.value_transform,
            terminated=terminated,
        )

    def _next_entry(self, tensordict: TensorDictBase, key: NestedKey) -> torch.Tensor:
        value = tensordict.get(("next", key), None)
        if value is None:
            raise KeyError(
                f"{type(self).__name__}: the input tensordict has no entry {('next', key)!r}"
            )
        expected = (*tensordict.batch_size, 1)
        if tuple(value.shape) != expected:
            raise ValueError(
                f"{type(self).__name__}: {('next', key)!r} must be shaped {expected} "
                f"(batch [*B, T] plus a trailing 1), got {tuple(value.shape)}"
            )
        return value

    def _value(
        self,
        tensordict: TensorDictBase,
        params: TensorDictBase | None,
        reader: str,
        where: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """The value network on a copy holding its inputs only (at the steps ``where``), so
        that the features a shared trunk writes stay out of ``tensordict``."""
        in_keys = self.value_network.in_keys
        require_keys(tensordict, in_keys, reader, type(self).__name__)
        tensordict = tensordict.select(*in_keys)
        if where is not None:
            tensordict = tensordict[where]
        if params is None:
            return self.value_network(tensordict).get(self.tensor_keys.value)
        with params.to_module(self.value_network):
            return self.value_network(tensordict).get(self.tensor_keys.value)

    def _bootstrap_value(
        self,
        tensordict: TensorDictBase,
        done: torch.Tensor,
        terminated: torch.Tensor,
        params: TensorDictBase | None,
    ) -> torch.Tensor:
        """``V(s_{t+1})`` shaped like the reward, computed only where the target uses it
        (zero elsewhere)."""
        needed = bootstrap_steps(done, terminated)
        bootstrap = torch.zeros(done.shape, device=done.device)
        if needed.any():
            value = self._value(
                tensordict.get("next"), params, "value network on next states", needed
            )
            bootstrap[needed] = value.to(bootstrap.dtype)
        return bootstrap
