"""The A3C loss, with or without the transformed Bellman operator (A3CTB)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import (
    ProbabilisticTensorDictSequential,
    TensorDictModule,
    TensorDictModuleBase,
)
from tensordict.utils import NestedKey
from torch import distributions as d
from torchrl.modules import ValueTransform
from torchrl.objectives import LossModule
from torchrl.objectives.utils import ValueEstimators, dispatch_value_estimator
from torchrl.objectives.value import ValueEstimatorBase

from torchrl_saev.objectives.common import (
    actor_critic_forward,
    require_keys,
    share_policy_params,
    state_value_network,
)
from torchrl_saev.objectives.transformed_bellman import (
    TransformedBellmanEstimator,
    bootstrap_steps,
)


class TBA3CLoss(LossModule):
    r"""A3C's loss on ``t_max`` segments, optionally with the transformed Bellman operator.

    For a segment :math:`s_t, a_t, r_t` (:math:`t < T`) with the n-step targets

    .. math::
        R_t = h\big(r_t + \gamma\, h^{-1}(R_{t+1})\big), \qquad
        R_T = V(s_T) \text{ (0 after a terminal)}

    computed by the loss's value estimator (by default
    :class:`~torchrl_saev.objectives.TransformedBellmanEstimator`, :math:`\gamma = 0.99`,
    :math:`h` the identity: plain A3C), the loss is

    .. math::
        L = \underbrace{-\frac{1}{N}\sum_t \log\pi(a_t|s_t)\,
              \operatorname{sg}\big(R_t - V(s_t)\big)}_{\texttt{loss\_objective}}
            \;\underbrace{-\,\beta\,\frac{1}{N}\sum_t \mathcal{H}\big(\pi(\cdot|s_t)\big)}
              _{\texttt{loss\_entropy}}
            \;+\;\underbrace{c_v\,\frac{1}{N}\sum_t \tfrac12\big(R_t - V(s_t)\big)^2}
              _{\texttt{loss\_critic}}

    where :math:`\operatorname{sg}` stops the gradient, :math:`\beta` is
    ``entropy_coeff``, :math:`c_v` is ``critic_coeff``, and the entropy is the
    distribution's exact one. ``gamma`` and :math:`h` are the estimator's, set
    as in TorchRL's losses: ``loss.make_value_estimator(gamma=0.99,
    value_transform=paper_value_transform())`` gives the paper's A3CTB (raw
    rewards; the critic predicts values in :math:`h`-space, so :math:`V`,
    :math:`R` and the bootstrap :math:`V(s_T)` are in that space). TorchRL's
    ``ValueEstimators.TD0``, ``TD1`` and ``TDLambda`` are accepted too, or any
    :class:`~torchrl.objectives.value.ValueEstimatorBase` class or instance
    whose ``value_estimate`` returns targets.

    The input is a collector batch ``[*B, T]`` with time as its last batch
    dimension, holding the actor's inputs, the action and the ``"next"`` entries
    (reward, done, terminated and the next observation). The targets are
    computed under ``torch.no_grad`` by the estimator's ``value_estimate`` (so
    :math:`V(s_t)` is evaluated once, by the loss, with gradients), written into
    the input under the ``value_target`` key (as TorchRL's value estimators do)
    and reported as a mean. The default estimator computes next-state values
    only for the last step of each row and for truncated steps. The input also
    receives the policy's distribution parameters of its states (e.g. ``logits``)
    with their graph, which a loss added to the same update reads instead of
    running the policy again (:class:`~torchrl_saev.objectives.TransferKLLoss`
    with ``reuse_logits=True``).

    The actor runs before the critic on the same data (see
    :func:`~torchrl_saev.objectives.common.actor_critic_forward`), so a critic
    that reads the actor's features, as :func:`~torchrl_saev.models.make_a3c_modules`
    builds it, shares its trunk; the estimator's default value network runs the
    actor's deterministic part first on next states for the same reason
    (:func:`~torchrl_saev.objectives.common.state_value_network`). The modules are
    used as given, not functionalised: actor and critic may share parameters,
    which therefore appear once in ``loss.parameters()`` and receive the sum of
    both heads' gradients from a single trunk pass.

    Args:
        actor_network: policy, a :class:`~tensordict.nn.ProbabilisticTensorDictSequential`
            (e.g. :class:`~torchrl.modules.ProbabilisticActor`) whose distribution has
            an analytic entropy (Categorical, OneHotCategorical).
        critic_network: value operator writing the ``value`` key.

    Keyword Args:
        entropy_coeff: :math:`\beta`, weight of the entropy bonus (paper: 0.01).
        critic_coeff: :math:`c_v`, weight of the value loss (paper: 0.5).
        reduction: ``"mean"`` | ``"sum"`` | ``"none"`` over the ``[*B, T]`` steps.
        gamma, value_transform: removed, as TorchRL's ``A2CLoss(gamma=...)``: a
            value other than ``None`` raises a ``TypeError``; pass them to
            :meth:`make_value_estimator`.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from tensordict.nn import TensorDictModule
        >>> from torch import nn
        >>> from torch.distributions import Categorical
        >>> from torchrl.modules import ProbabilisticActor, ValueOperator
        >>> from torchrl_saev.functional import paper_value_transform
        >>> from torchrl_saev.objectives import TBA3CLoss
        >>> actor = ProbabilisticActor(
        ...     TensorDictModule(nn.Linear(4, 2), in_keys=["observation"], out_keys=["logits"]),
        ...     in_keys=["logits"], distribution_class=Categorical)
        >>> critic = ValueOperator(nn.Linear(4, 1), in_keys=["observation"])
        >>> loss = TBA3CLoss(actor, critic)
        >>> loss = loss.make_value_estimator(gamma=0.99, value_transform=paper_value_transform())
        >>> batch = [2, 5]  # two rows of t_max = 5 steps
        >>> data = TensorDict({
        ...     "observation": torch.randn(*batch, 4),
        ...     "action": torch.randint(2, batch),
        ...     ("next", "observation"): torch.randn(*batch, 4),
        ...     ("next", "reward"): torch.randn(*batch, 1),
        ...     ("next", "done"): torch.zeros(*batch, 1, dtype=torch.bool),
        ...     ("next", "terminated"): torch.zeros(*batch, 1, dtype=torch.bool),
        ... }, batch)
        >>> out = loss(data)
        >>> sorted(out.keys())
        ['entropy', 'loss_critic', 'loss_entropy', 'loss_objective', 'value_target']
        >>> sum(out[k] for k in out.keys() if k.startswith("loss_")).backward()
        >>> data["value_target"].shape
        torch.Size([2, 5, 1])
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable tensordict keys, set with ``loss.set_keys(name=key)``; the value
        estimator reads the same ones.

        Attributes:
            value_target: where the n-step targets are written. Defaults to ``"value_target"``.
            value: the critic's output. Defaults to ``"state_value"``.
            action: the action taken. Defaults to ``"action"``.
            reward: reward, read under ``"next"``. Defaults to ``"reward"``.
            done: end of a trajectory, read under ``"next"``. Defaults to ``"done"``.
            terminated: true terminal (no bootstrap), read under ``"next"``.
                Defaults to ``"terminated"``. Truncation is ``done & ~terminated``,
                exactly what the return bootstraps on, so it needs no key of its own.
        """

        value_target: NestedKey = "value_target"
        value: NestedKey = "state_value"
        action: NestedKey = "action"
        reward: NestedKey = "reward"
        done: NestedKey = "done"
        terminated: NestedKey = "terminated"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    default_value_estimator = TransformedBellmanEstimator
    SUPPORTED_VALUE_ESTIMATORS = (
        ValueEstimators.TD0,
        ValueEstimators.TD1,
        ValueEstimators.TDLambda,
    )
    _schedulable_buffers = frozenset({"entropy_coeff", "critic_coeff"})
    _reductions = ("mean", "sum", "none")

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        critic_network: TensorDictModule,
        *,
        entropy_coeff: float = 0.01,
        critic_coeff: float = 0.5,
        reduction: str = "mean",
        gamma: float | None = None,
        value_transform: ValueTransform | None = None,
    ) -> None:
        if gamma is not None or value_transform is not None:
            raise TypeError(
                "TBA3CLoss: gamma and value_transform belong to the value estimator: "
                "loss.make_value_estimator(gamma=..., value_transform=...)"
            )
        if reduction not in self._reductions:
            raise ValueError(
                f"TBA3CLoss: reduction must be one of {self._reductions}, got {reduction!r}"
            )
        super().__init__()
        self.actor_network = actor_network
        self.critic_network = critic_network
        self.reduction = reduction
        self.register_coeff_buffer("entropy_coeff", entropy_coeff)
        self.register_coeff_buffer("critic_coeff", critic_coeff)
        # set by make_value_estimator: whether the estimator's next-state values are this
        # loss's own critic, so that forward computes them in its own trunk pass
        self._own_bootstrap = False

    @property
    def functional(self) -> bool:
        return False

    @property
    def state_value_network(self) -> TensorDictModuleBase:
        """The critic as a value network on a state's own entries (the estimators'
        ``value_network``); see :func:`~torchrl_saev.objectives.common.state_value_network`."""
        return state_value_network(self.actor_network, self.critic_network)

    def make_value_estimator(
        self,
        value_type: ValueEstimators | type[ValueEstimatorBase] | ValueEstimatorBase | None = None,
        **hyperparams,
    ) -> TBA3CLoss:
        """Sets the estimator of the targets, as TorchRL's losses do; returns the loss.

        Args:
            value_type: ``None`` (:attr:`default_value_estimator`,
                :class:`~torchrl_saev.objectives.TransformedBellmanEstimator`), a
                member of :attr:`SUPPORTED_VALUE_ESTIMATORS`, an estimator class
                (built with ``hyperparams``) or an instance (used as is).
            **hyperparams: the estimator's keyword arguments, e.g. ``gamma`` and
                ``value_transform``. ``value_network`` defaults to
                :attr:`state_value_network`.

        The estimator's keys are set to the loss's (``set_keys``).
        """
        if value_type is None:
            value_type = self.default_value_estimator
        if isinstance(value_type, ValueEstimatorBase):
            if hyperparams:
                raise ValueError(
                    "TBA3CLoss.make_value_estimator: an estimator instance takes no "
                    f"hyperparameters, got {sorted(hyperparams)}"
                )
            super().make_value_estimator(value_type)
        else:
            own = "value_network" not in hyperparams
            hyperparams.setdefault("value_network", self.state_value_network)
            if isinstance(value_type, type) and issubclass(value_type, ValueEstimatorBase):
                super().make_value_estimator(value_type, **hyperparams)
            else:
                hyperparams.setdefault("device", self._default_device)
                dispatch_value_estimator(
                    self, value_type, supported=self.SUPPORTED_VALUE_ESTIMATORS, **hyperparams
                )
        self._own_bootstrap = isinstance(value_type, type) and issubclass(
            value_type, TransformedBellmanEstimator
        )
        self._own_bootstrap = self._own_bootstrap and own
        self._forward_value_estimator_keys()
        return self

    @property
    def in_keys(self) -> list[NestedKey]:
        keys = self.tensor_keys
        step_keys = list(self.actor_network.in_keys)
        step_keys += [
            k for k in self.critic_network.in_keys if k not in self.actor_network.out_keys
        ]
        return list(
            dict.fromkeys(
                [
                    keys.action,
                    *step_keys,
                    ("next", keys.reward),
                    ("next", keys.done),
                    ("next", keys.terminated),
                    *[("next", key) for key in self.state_value_network.in_keys],
                ]
            )
        )

    @property
    def out_keys(self) -> list[str]:
        return ["loss_objective", "loss_critic", "loss_entropy", "entropy", "value_target"]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if tensordict.batch_dims < 1:
            raise ValueError(
                "TBA3CLoss: the input tensordict needs a time dimension (batch [*B, T]), "
                f"got batch_size {tuple(tensordict.batch_size)}"
            )
        keys = self.tensor_keys
        estimator = self.value_estimator
        if self._own_bootstrap:
            dist, value, next_value = self._forward_with_bootstrap(tensordict)
        else:
            dist, value = actor_critic_forward(
                self.actor_network,
                self.critic_network,
                tensordict,
                value_key=keys.value,
                loss="TBA3CLoss",
            )
            next_value = None
        with torch.no_grad():
            target = estimator.value_estimate(tensordict, next_value=next_value)
        tensordict.set(keys.value_target, target)
        if value.shape != target.shape:
            raise ValueError(
                f"TBA3CLoss: the critic's {keys.value!r} is shaped {tuple(value.shape)}, "
                f"expected {tuple(target.shape)} like the reward"
            )
        action = tensordict.get(keys.action)
        if action.requires_grad:
            raise RuntimeError(f"TBA3CLoss: the stored {keys.action!r} requires grad")
        log_prob = dist.log_prob(action).unsqueeze(-1)
        entropy = dist.entropy().unsqueeze(-1)
        error = target - value
        losses = {
            "loss_objective": -log_prob * error.detach(),
            "loss_entropy": -self.entropy_coeff * entropy,
            "loss_critic": self.critic_coeff * 0.5 * error.pow(2),
        }
        out = TensorDict(
            {
                name: self._reduce_loss(loss, tensordict).squeeze(-1)
                for name, loss in losses.items()
            },
            batch_size=[],
        )
        out.set("entropy", entropy.detach().mean())
        out.set("value_target", target.mean())
        return out

    def _forward_with_bootstrap(
        self, tensordict: TensorDictBase
    ) -> tuple[d.Distribution, torch.Tensor, torch.Tensor]:
        """The policy and value of the segment's states and the bootstrap values
        :math:`V(s_{t+1})` the targets use, from one pass of the network over both.

        Measured on the 88x88 network (1 thread): the separate no-grad pass over the one
        bootstrap state per segment cost 4.6 ms of a 30 ms update (a batch of one runs
        the convolutions and fc1's 4M weights at their worst); in the same batch as the
        20 states it costs one row more. The values are those of the same weights, the
        bootstrap ones detached, so the targets are those of a separate pass.
        """
        keys = self.tensor_keys
        state_keys = self.state_value_network.in_keys
        require_keys(tensordict, state_keys, "actor and critic", "TBA3CLoss")
        done = self.value_estimator._next_entry(tensordict, keys.done).bool()
        terminated = self.value_estimator._next_entry(tensordict, keys.terminated).bool()
        needed = bootstrap_steps(done, terminated)
        next_states = tensordict.get("next")
        require_keys(next_states, state_keys, "critic on next states", "TBA3CLoss")
        steps = tensordict.select(*state_keys).reshape(-1)
        joint = torch.cat([steps, next_states.select(*state_keys)[needed]], 0)
        self.actor_network.get_dist_params(joint)
        values = self.critic_network(joint).get(keys.value)
        count = steps.shape[0]
        own = joint[:count].reshape(tensordict.batch_size)
        dist = self.actor_network.build_dist_from_params(own)
        share_policy_params(self.actor_network, own, tensordict)
        value = values[:count].reshape(*tensordict.batch_size, *values.shape[1:])
        next_value = torch.zeros(done.shape, dtype=values.dtype, device=values.device)
        next_value[needed] = values[count:].detach()
        return dist, value, next_value
