"""The A3C loss, with or without the transformed Bellman operator (A3CTB)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictModule
from tensordict.utils import NestedKey
from torch import distributions as d
from torchrl.modules import ValueTransform
from torchrl.objectives import LossModule

from torchrl_saev.functional import transformed_nstep_return


def _require_keys(tensordict: TensorDictBase, keys, reader: str, loss: str) -> None:
    present = set(tensordict.keys(include_nested=True))
    missing = [key for key in keys if key not in present]
    if missing:
        raise KeyError(
            f"{loss}: the input tensordict has no entry {missing} read by the {reader}; "
            f"it holds {sorted(map(str, present))}"
        )


def like_value(
    entry: torch.Tensor, value: torch.Tensor, *, key: NestedKey, loss: str
) -> torch.Tensor:
    """``entry`` shaped like the critic's value ``[*B, 1]``; a ``[*B]`` entry (as TorchRL's
    ``priority_weight``) gets the trailing 1. Any other shape is an error naming ``key``."""
    if entry.shape == value.shape[:-1]:
        entry = entry.unsqueeze(-1)
    if entry.shape != value.shape:
        raise ValueError(
            f"{loss}: {key!r} must be shaped {tuple(value.shape)} like the critic's value "
            f"(or without the trailing 1), got {tuple(entry.shape)}"
        )
    return entry.to(value.dtype)


def actor_critic_forward(
    actor: ProbabilisticTensorDictSequential,
    critic: TensorDictModule,
    tensordict: TensorDictBase,
    *,
    value_key: NestedKey,
    loss: str,
) -> tuple[d.Distribution, torch.Tensor]:
    """Runs the actor, then the critic, on ``tensordict``; returns ``(dist, value)``.

    The actor runs on a copy holding only its inputs, so that the features it
    writes (e.g. ``"hidden"``) are fresh and carry gradients; a critic reading
    them gets these, never stale ones a collector may have stored in
    ``tensordict``. Thus a shared trunk runs once and receives the gradients of
    both heads through one graph. A critic on the raw observation (any TorchRL
    ``ValueOperator``) reads it from ``tensordict`` as usual. ``tensordict``
    itself is not modified.
    """
    _require_keys(tensordict, actor.in_keys, "actor", loss)
    actor_td = tensordict.select(*actor.in_keys)
    dist = actor.get_dist(actor_td)
    critic_td = tensordict.select(*critic.in_keys, strict=False)
    critic_td.update(actor_td.select(*critic.in_keys, strict=False))
    _require_keys(critic_td, critic.in_keys, "critic", loss)
    return dist, critic(critic_td).get(value_key)


class TBA3CLoss(LossModule):
    r"""A3C's loss on ``t_max`` segments, optionally with the transformed Bellman operator.

    For a segment :math:`s_t, a_t, r_t` (:math:`t < T`) with the n-step targets

    .. math::
        R_t = h\big(r_t + \gamma\, h^{-1}(R_{t+1})\big), \qquad
        R_T = V(s_T) \text{ (0 after a terminal)}

    (:func:`~torchrl_saev.functional.transformed_nstep_return`; :math:`h` is the
    identity for plain A3C), the loss is

    .. math::
        L = \underbrace{-\frac{1}{N}\sum_t \log\pi(a_t|s_t)\,
              \operatorname{sg}\big(R_t - V(s_t)\big)}_{\texttt{loss\_objective}}
            \;\underbrace{-\,\beta\,\frac{1}{N}\sum_t \mathcal{H}\big(\pi(\cdot|s_t)\big)}
              _{\texttt{loss\_entropy}}
            \;+\;\underbrace{c_v\,\frac{1}{N}\sum_t \tfrac12\big(R_t - V(s_t)\big)^2}
              _{\texttt{loss\_critic}}

    where :math:`\operatorname{sg}` stops the gradient, :math:`\beta` is
    ``entropy_coeff``, :math:`c_v` is ``critic_coeff``, and the entropy is the
    distribution's exact one. With a ``value_transform`` the critic predicts
    values in :math:`h`-space, so :math:`V` is used as output and :math:`R` and
    the bootstrap :math:`V(s_T)` are in that space (the paper's A3CTB, with raw
    rewards); without, this is plain A3C (on rewards clipped by the environment).

    The input is a collector batch ``[*B, T]`` with time as its last batch
    dimension, holding the actor's inputs, the action and the ``"next"`` entries
    (reward, done, terminated and the next observation). The targets are
    computed under ``torch.no_grad``, written into the input under the
    ``value_target`` key (as TorchRL's value estimators do) and reported as a
    mean.

    Bootstrap values are computed only where the target uses them: for the
    last step of each row and for truncated steps (done, not terminated) inside
    the segment, never after a terminal. Without truncations that is one
    next-state forward per row instead of ``T``, which matters when the
    learner runs this ~25 times a second on CPU.

    The actor runs before the critic on the same data (see
    :func:`actor_critic_forward`), so a critic that reads the actor's features,
    as :func:`~torchrl_saev.models.make_a3c_modules` builds it, shares its trunk:
    on next states the actor's deterministic part runs first for the same
    reason. The modules are used as given, not functionalised: actor and critic
    may share parameters, which therefore appear once in ``loss.parameters()``
    and receive the sum of both heads' gradients from a single trunk pass.

    Args:
        actor_network: policy, a :class:`~tensordict.nn.ProbabilisticTensorDictSequential`
            (e.g. :class:`~torchrl.modules.ProbabilisticActor`) whose distribution has
            an analytic entropy (Categorical, OneHotCategorical).
        critic_network: value operator writing the ``value`` key.

    Keyword Args:
        gamma: discount factor.
        value_transform: :math:`h`, e.g. :func:`~torchrl_saev.functional.paper_value_transform`;
            ``None`` for plain A3C.
        entropy_coeff: :math:`\beta`, weight of the entropy bonus (paper: 0.01).
        critic_coeff: :math:`c_v`, weight of the value loss (paper: 0.5).
        reduction: ``"mean"`` | ``"sum"`` | ``"none"`` over the ``[*B, T]`` steps.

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
        >>> loss = TBA3CLoss(actor, critic, value_transform=paper_value_transform())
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
        """Configurable tensordict keys, set with ``loss.set_keys(name=key)``.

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
    _schedulable_buffers = frozenset({"entropy_coeff", "critic_coeff"})
    _reductions = ("mean", "sum", "none")

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        critic_network: TensorDictModule,
        *,
        gamma: float = 0.99,
        value_transform: ValueTransform | None = None,
        entropy_coeff: float = 0.01,
        critic_coeff: float = 0.5,
        reduction: str = "mean",
    ) -> None:
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"TBA3CLoss: gamma must be in [0, 1], got {gamma}")
        if reduction not in self._reductions:
            raise ValueError(
                f"TBA3CLoss: reduction must be one of {self._reductions}, got {reduction!r}"
            )
        super().__init__()
        self.actor_network = actor_network
        self.critic_network = critic_network
        self.value_transform = value_transform
        self.gamma = float(gamma)
        self.reduction = reduction
        self.register_coeff_buffer("entropy_coeff", entropy_coeff)
        self.register_coeff_buffer("critic_coeff", critic_coeff)

    @property
    def functional(self) -> bool:
        return False

    @property
    def _critic_reads_actor(self) -> bool:
        return bool(set(self.critic_network.in_keys) & set(self.actor_network.out_keys))

    @property
    def _next_state_keys(self) -> list[NestedKey]:
        """What a next-state value needs: the critic's inputs, or the actor's when
        the critic reads the actor's features."""
        keys = list(self.critic_network.in_keys)
        if self._critic_reads_actor:
            keys = list(dict.fromkeys([*self.actor_network.in_keys, *keys]))
            keys = [key for key in keys if key not in self.actor_network.out_keys]
        return keys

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
                    *[("next", key) for key in self._next_state_keys],
                ]
            )
        )

    @property
    def out_keys(self) -> list[str]:
        return ["loss_objective", "loss_critic", "loss_entropy", "entropy", "value_target"]

    def _next_entry(self, tensordict: TensorDictBase, key: NestedKey) -> torch.Tensor:
        value = tensordict.get(("next", key), None)
        if value is None:
            raise KeyError(f"TBA3CLoss: the input tensordict has no entry {('next', key)!r}")
        expected = (*tensordict.batch_size, 1)
        if tuple(value.shape) != expected:
            raise ValueError(
                f"TBA3CLoss: {('next', key)!r} must be shaped {expected} (batch [*B, T] plus "
                f"a trailing 1), got {tuple(value.shape)}"
            )
        return value

    def _state_value(self, tensordict: TensorDictBase) -> torch.Tensor:
        if self._critic_reads_actor:
            self.actor_network.get_dist_params(tensordict)
        return self.critic_network(tensordict).get(self.tensor_keys.value)

    @torch.no_grad()
    def _bootstrap_value(
        self, tensordict: TensorDictBase, done: torch.Tensor, terminated: torch.Tensor
    ) -> torch.Tensor:
        """``V(s_{t+1})`` shaped like the reward, computed only where it is used."""
        needed = done.squeeze(-1).clone()
        needed[..., -1] = True
        needed &= ~terminated.squeeze(-1)
        bootstrap = torch.zeros(done.shape, device=done.device)
        if needed.any():
            next_td = tensordict.get("next")
            _require_keys(next_td, self._next_state_keys, "critic on next states", "TBA3CLoss")
            next_td = next_td.select(*self._next_state_keys)[needed]
            bootstrap[needed] = self._state_value(next_td).to(bootstrap.dtype)
        return bootstrap

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if tensordict.batch_dims < 1:
            raise ValueError(
                "TBA3CLoss: the input tensordict needs a time dimension (batch [*B, T]), "
                f"got batch_size {tuple(tensordict.batch_size)}"
            )
        keys = self.tensor_keys
        reward = self._next_entry(tensordict, keys.reward)
        done = self._next_entry(tensordict, keys.done).bool()
        terminated = self._next_entry(tensordict, keys.terminated).bool()
        bootstrap = self._bootstrap_value(tensordict, done, terminated)
        target = transformed_nstep_return(
            reward,
            done,
            bootstrap,
            gamma=self.gamma,
            value_transform=self.value_transform,
            terminated=terminated,
        )
        tensordict.set(keys.value_target, target)

        dist, value = actor_critic_forward(
            self.actor_network,
            self.critic_network,
            tensordict,
            value_key=keys.value,
            loss="TBA3CLoss",
        )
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
