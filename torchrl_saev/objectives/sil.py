"""The self-imitation learning (SIL) loss on replayed ``(s, a, G)`` samples."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictModule
from tensordict.utils import NestedKey
from torch.nn import functional as F
from torchrl.objectives import LossModule

from torchrl_saev.objectives.common import actor_critic_forward, like_value


class SILLoss(LossModule):
    r"""SIL's off-policy actor-critic loss (paper section 2.4, used in A3CTB+SIL, 3.1).

    For replayed samples :math:`(s_i, a_i, G_i)` with weights :math:`w_i`
    (importance weights of a prioritized sampler, 1 by default) and the
    advantage :math:`A_i = (G_i - V(s_i))_+`, over the
    :math:`n = \max(|\{i: G_i > V(s_i)\}|, \texttt{min\_count})` samples whose
    return beats the value:

    .. math::
        L^{sil}_{policy} = \frac{1}{n}\sum_i w_i\, \big(-\log\pi(a_i|s_i)\big)\,
            \operatorname{sg}(A_i), \qquad
        L^{sil}_{value} = \beta^{sil}\, \frac{1}{n}\sum_i w_i\, \tfrac12 A_i^2

    where :math:`\operatorname{sg}` stops the gradient. Samples with
    :math:`G \le V` contribute nothing (no gradient either). The quantity to
    minimise is the sum of the ``loss_*`` entries.

    ``G`` is read precomputed from the input (``"return"``, e.g. from
    :func:`~torchrl_saev.functional.transformed_episode_return`) and must be in
    the space the critic predicts: with the transformed Bellman operator both
    ``G`` and ``V`` are in :math:`h`-space, so the loss takes no transform
    itself. Because :math:`h` is strictly increasing, which samples count
    (:math:`G > V`) is the same in either space; only the magnitudes differ.

    Options from the authors' SIL code (github.com/junhyukoh/self-imitation-learning),
    all off by default:

    - ``advantage_clip`` :math:`c`: the policy weight becomes
      :math:`\min(A_i, c)`, and the value term the Huber loss of :math:`A_i` at
      threshold :math:`c`, whose gradient is that clipped advantage, as in the
      original code.
    - ``max_nlogp``: caps :math:`-\log\pi` at this value with a straight-through
      gradient, as in the original code: the reported policy loss is capped,
      the gradient is the uncapped one.
    - ``entropy_coeff`` :math:`\beta_H`: adds ``loss_sil_entropy``
      :math:`= -\beta_H \frac{1}{n}\sum_{i: G_i > V_i} w_i\,\mathcal{H}(\pi(\cdot|s_i))`.

    Besides the losses, ``forward`` returns ``sil_valid_fraction`` (the fraction
    of samples with :math:`G > V`) and ``sil_advantage`` (the clipped
    advantages summed and divided by :math:`n`, the original code's
    ``mean_adv``), and writes each sample's clipped :math:`A_i` (detached, shaped
    like ``G``) into the input tensordict under the ``priority`` key
    (``"sil_priority"``), the priority the original code gave its prioritized
    replay; pass it to the sampler's ``update_priority``.

    The actor runs before the critic on the same data (see
    :func:`~torchrl_saev.objectives.common.actor_critic_forward`), so a critic on
    the actor's features shares its trunk; modules are used as given.

    Args:
        actor_network: policy, a :class:`~tensordict.nn.ProbabilisticTensorDictSequential`.
        critic_network: value operator writing the ``value`` key.

    Keyword Args:
        value_coeff: :math:`\beta^{sil}` (paper: 0.5; the authors' code used 0.1).
        min_count: lower bound of the normaliser :math:`n` (the original code used 64).
        advantage_clip: :math:`c`, or ``None`` for no clipping.
        max_nlogp: cap of :math:`-\log\pi`, or ``None``.
        entropy_coeff: :math:`\beta_H`; ``0`` leaves the entropy term out.
        reduction: ``"sum_over_count"`` (the paper's :math:`\frac1n\sum`),
            ``"mean"`` (over all samples), ``"sum"``, or ``"none"`` (per-sample
            weighted terms, shaped like ``G``).

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from tensordict.nn import TensorDictModule
        >>> from torch import nn
        >>> from torch.distributions import Categorical
        >>> from torchrl.modules import ProbabilisticActor, ValueOperator
        >>> from torchrl_saev.objectives import SILLoss
        >>> actor = ProbabilisticActor(
        ...     TensorDictModule(nn.Linear(4, 2), in_keys=["observation"], out_keys=["logits"]),
        ...     in_keys=["logits"], distribution_class=Categorical)
        >>> critic = ValueOperator(nn.Linear(4, 1), in_keys=["observation"])
        >>> loss = SILLoss(actor, critic)
        >>> samples = TensorDict({
        ...     "observation": torch.randn(8, 4),
        ...     "action": torch.randint(2, (8,)),
        ...     "return": torch.full((8, 1), 10.0),
        ... }, [8])
        >>> out = loss(samples)
        >>> sorted(out.keys())
        ['loss_sil_policy', 'loss_sil_value', 'sil_advantage', 'sil_valid_fraction']
        >>> (out["loss_sil_policy"] + out["loss_sil_value"]).backward()
        >>> samples["sil_priority"].shape
        torch.Size([8, 1])
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable tensordict keys, set with ``loss.set_keys(name=key)``.

        Attributes:
            returns: the (transformed) Monte-Carlo return ``G``. Defaults to ``"return"``.
            action: the action taken. Defaults to ``"action"``.
            value: the critic's output. Defaults to ``"state_value"``.
            priority_weight: per-sample importance weights; absent means 1.
                Defaults to ``"priority_weight"``, the entry TorchRL's prioritized
                replay buffers add to their samples.
            priority: where the per-sample clipped ``(G - V)+`` is written.
                Defaults to ``"sil_priority"``.
        """

        returns: NestedKey = "return"
        action: NestedKey = "action"
        value: NestedKey = "state_value"
        priority_weight: NestedKey = "priority_weight"
        priority: NestedKey = "sil_priority"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    _schedulable_buffers = frozenset({"value_coeff", "entropy_coeff"})
    _reductions = ("sum_over_count", "mean", "sum", "none")

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        critic_network: TensorDictModule,
        *,
        value_coeff: float = 0.5,
        min_count: float = 1,
        advantage_clip: float | None = None,
        max_nlogp: float | None = None,
        entropy_coeff: float = 0.0,
        reduction: str = "sum_over_count",
    ) -> None:
        if reduction not in self._reductions:
            raise ValueError(
                f"SILLoss: reduction must be one of {self._reductions}, got {reduction!r}"
            )
        for name, value in (("value_coeff", value_coeff), ("entropy_coeff", entropy_coeff)):
            if value < 0:
                raise ValueError(f"SILLoss: {name} must be >= 0, got {value}")
        if min_count < 1:
            raise ValueError(f"SILLoss: min_count must be >= 1, got {min_count}")
        for name, value in (("advantage_clip", advantage_clip), ("max_nlogp", max_nlogp)):
            if value is not None and value <= 0:
                raise ValueError(f"SILLoss: {name} must be > 0 or None, got {value}")
        super().__init__()
        self.actor_network = actor_network
        self.critic_network = critic_network
        self.min_count = float(min_count)
        self.advantage_clip = advantage_clip
        self.max_nlogp = max_nlogp
        self.entropy_bonus = entropy_coeff > 0
        self.reduction = reduction
        self.register_coeff_buffer("value_coeff", value_coeff)
        self.register_coeff_buffer("entropy_coeff", entropy_coeff)

    @property
    def functional(self) -> bool:
        return False

    @property
    def in_keys(self) -> list[NestedKey]:
        keys = self.tensor_keys
        critic_keys = [
            k for k in self.critic_network.in_keys if k not in self.actor_network.out_keys
        ]
        return list(
            dict.fromkeys([*self.actor_network.in_keys, *critic_keys, keys.action, keys.returns])
        )

    @property
    def out_keys(self) -> list[str]:
        outs = ["loss_sil_policy", "loss_sil_value"]
        if self.entropy_bonus:
            outs.append("loss_sil_entropy")
        return [*outs, "sil_valid_fraction", "sil_advantage"]

    def _reduce(self, per_sample: torch.Tensor, count: torch.Tensor) -> torch.Tensor:
        if self.reduction == "sum_over_count":
            return per_sample.sum() / count
        if self.reduction == "mean":
            return per_sample.mean()
        if self.reduction == "sum":
            return per_sample.sum()
        return per_sample

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        keys = self.tensor_keys
        dist, value = actor_critic_forward(
            self.actor_network,
            self.critic_network,
            tensordict,
            value_key=keys.value,
            loss="SILLoss",
        )
        returns = tensordict.get(keys.returns, None)
        if returns is None:
            raise KeyError(f"SILLoss: the input tensordict has no return entry {keys.returns!r}")
        returns = like_value(returns, value, key=keys.returns, loss="SILLoss")
        weight = tensordict.get(keys.priority_weight, None)
        if weight is not None:
            weight = like_value(weight, value, key=keys.priority_weight, loss="SILLoss")
        action = tensordict.get(keys.action)
        if action.requires_grad:
            raise RuntimeError(f"SILLoss: the stored {keys.action!r} requires grad")
        nlogp = -dist.log_prob(action).reshape(value.shape)
        if self.max_nlogp is not None:
            nlogp = nlogp + (nlogp.clamp_max(self.max_nlogp) - nlogp).detach()

        gap = returns - value
        valid = gap.detach() > 0
        positive = gap.clamp_min(0.0)
        if self.advantage_clip is None:
            advantage = positive.detach()
            value_term = 0.5 * positive.pow(2)
        else:
            advantage = positive.detach().clamp_max(self.advantage_clip)
            value_term = F.huber_loss(
                positive, torch.zeros_like(positive), reduction="none", delta=self.advantage_clip
            )
        # where, not a product with 0: -log pi may be inf for an action the
        # policy now rules out, and inf * 0 would poison the batch.
        zeros = torch.zeros_like(value)
        per_sample = {
            "loss_sil_policy": torch.where(valid, advantage * nlogp, zeros),
            "loss_sil_value": self.value_coeff * value_term,
        }
        if self.entropy_bonus:
            entropy = dist.entropy().reshape(value.shape)
            per_sample["loss_sil_entropy"] = -self.entropy_coeff * torch.where(
                valid, entropy, zeros
            )
        count = valid.sum().to(value.dtype).clamp_min(self.min_count)
        out = TensorDict(
            {
                name: self._reduce(term if weight is None else weight * term, count)
                for name, term in per_sample.items()
            },
            batch_size=[],
        )
        out.set("sil_valid_fraction", valid.to(value.dtype).mean())
        out.set("sil_advantage", advantage.sum() / count)
        tensordict.set(keys.priority, advantage)
        return out
