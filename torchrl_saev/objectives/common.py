"""Helpers shared by the losses, their learners and the value estimator: the total loss,
key checks, shapes, and running an actor-critic whose critic may read the actor's features."""

from __future__ import annotations

from collections.abc import Iterable

import torch
from tensordict import TensorDictBase
from tensordict.nn import (
    ProbabilisticTensorDictSequential,
    TensorDictModule,
    TensorDictModuleBase,
)
from tensordict.utils import NestedKey
from torch import distributions as d


def require_keys(
    tensordict: TensorDictBase, keys: Iterable[NestedKey], reader: str, owner: str
) -> None:
    """Raises a ``KeyError`` naming the ``keys`` the ``reader`` (e.g. ``"critic"``) of
    ``owner`` (a loss or estimator name) needs and ``tensordict`` lacks, and what it holds."""
    present = set(tensordict.keys(include_nested=True))
    missing = [key for key in keys if key not in present]
    if missing:
        raise KeyError(
            f"{owner}: the input tensordict has no entry {missing} read by the {reader}; "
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
    ``ValueOperator``) reads it from ``tensordict`` as usual. Of what the actor
    computes, ``tensordict`` receives only its distribution's parameters (e.g.
    ``"logits"``), with their graph (:func:`share_policy_params`).
    """
    require_keys(tensordict, actor.in_keys, "actor", loss)
    actor_td = tensordict.select(*actor.in_keys)
    dist = actor.get_dist(actor_td)
    share_policy_params(actor, actor_td, tensordict)
    critic_td = tensordict.select(*critic.in_keys, strict=False)
    critic_td.update(actor_td.select(*critic.in_keys, strict=False))
    require_keys(critic_td, critic.in_keys, "critic", loss)
    return dist, critic(critic_td).get(value_key)


class _ActorFeaturesCritic(TensorDictModuleBase):
    """The actor's deterministic part (its features), then the critic on them."""

    def __init__(self, actor: ProbabilisticTensorDictSequential, critic: TensorDictModule) -> None:
        super().__init__()
        self.actor = actor
        self.critic = critic
        keys = dict.fromkeys([*actor.in_keys, *critic.in_keys])
        self.in_keys = [key for key in keys if key not in actor.out_keys]
        self.out_keys = list(critic.out_keys)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        self.actor.get_dist_params(tensordict)
        return self.critic(tensordict)


def share_policy_params(
    actor: ProbabilisticTensorDictSequential, computed: TensorDictBase, batch: TensorDictBase
) -> None:
    """Writes into ``batch`` the actor's distribution parameters (e.g. ``"logits"``) that
    this update's pass computed on ``batch``'s states (``computed``), graph and all, so that
    another loss of the same update on the same batch reads them rather than running the
    actor again (:func:`stored_logits`). They replace what a collector may have stored
    there (without a graph)."""
    for key in actor.dist_params_keys:
        batch.set(key, computed.get(key))


def stored_logits(tensordict: TensorDictBase, key: NestedKey) -> torch.Tensor | None:
    """``tensordict``'s ``key`` when an earlier loss of this update wrote it with its graph
    (:func:`share_policy_params`); ``None`` when it is absent, or stored without one (a
    collector's, or under ``torch.no_grad``), or when gradients are off. The caller must
    know that the earlier loss ran its own actor: only then are these its logits."""
    if not torch.is_grad_enabled() or key not in tensordict.keys(include_nested=True):
        return None
    logits = tensordict.get(key)
    return logits if logits.requires_grad else None


def state_value_network(
    actor: ProbabilisticTensorDictSequential, critic: TensorDictModule
) -> TensorDictModuleBase:
    """The module computing a state's value from that state's entries, for a value estimator.

    That is ``critic`` itself when it reads the observation (a TorchRL
    ``ValueOperator``). When it reads features the actor writes, as
    :func:`~torchrl_saev.models.make_a3c_modules`'s shared trunk does, it is the
    actor's deterministic part followed by the critic, whose ``in_keys`` are the
    actor's inputs: so the value of a next state, which carries no features, can
    be computed. The modules are used as given (no copy).
    """
    if set(critic.in_keys) & set(actor.out_keys):
        return _ActorFeaturesCritic(actor, critic)
    return critic


def total_loss(losses: TensorDictBase) -> torch.Tensor:
    """The sum of every ``loss_*`` entry of a loss module's output, as TorchRL's trainers
    take it: a loss that adds a term is trained on it without its caller knowing its name."""
    terms = [value for key, value in losses.items() if key.startswith("loss_")]
    if not terms:
        raise KeyError(f"the loss module returned no loss_* entry, only {sorted(losses.keys())}")
    return sum(terms)
