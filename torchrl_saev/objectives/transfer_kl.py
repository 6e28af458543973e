"""A KL penalty that holds the policy near the transferred one (beyond the paper)."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import ProbabilisticTensorDictSequential
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from torchrl_saev.objectives.common import stored_logits


class TransferKLLoss(LossModule):
    r"""The KL divergence from the transferred policy :math:`\pi_0` to the current one,
    on the states of the batch, as the behaviour-cloning regularisers of DQfD and DAPG
    keep a policy near its demonstrations:

    .. math::
        L^{KL} = c_t\, \frac{1}{N}\sum_{i=1}^{N} \sum_a \pi_0(a|s_i)
            \big(\log \pi_0(a|s_i) - \log \pi_\theta(a|s_i)\big)

    :math:`\pi_0` is a frozen copy of the actor taken by :meth:`set_reference` (after the
    transfer; no gradient reaches it). :math:`c_t` is the buffer ``kl_coeff``, which a
    schedule anneals (``loss.kl_coeff = 0.1``: TorchRL's in-place coefficient update;
    ``transfer.kl_coeff`` and ``transfer.kl_decay_steps`` in the training config).
    Added to :class:`~torchrl_saev.objectives.TBA3CLoss` on the A3C updates, it
    penalises moving off the pre-trained policy in proportion to how far it moves.

    Args:
        actor_network: the policy, a :class:`~tensordict.nn.ProbabilisticTensorDictSequential`
            whose distribution has ``logits`` (a categorical policy).

    Keyword Args:
        kl_coeff: :math:`c`, the starting coefficient (``>= 0``).
        kl_target: ``None``, or a target KL that the coefficient is adapted to hold, as
            TorchRL's :class:`~torchrl.objectives.KLPENPPOLoss` adapts its ``beta``: after
            each forward in training mode it is multiplied by ``increment`` when the
            measured KL exceeds ``1.5 kl_target`` and by ``decrement`` when it is below
            ``kl_target / 1.5``, within ``[1e-8, 1e8]`` (a coefficient halved to 0 could
            never grow again). A schedule then leaves it alone
            (``transfer.kl_target``).
        increment, decrement: the factors of that adaptation (``>= 1`` and ``<= 1``).
        reuse_logits: read the batch's ``logits`` when a loss earlier in the same update
            wrote them with their graph from this same actor (as
            :class:`~torchrl_saev.objectives.TBA3CLoss` does) instead of running the
            policy a second time; the penalty and its gradients are the same. Only the
            caller knows that the earlier loss ran this actor, hence off by default.

    ``forward`` returns ``loss_transfer_kl`` (:math:`L^{KL}`) and ``transfer_kl`` (the
    unscaled, detached mean KL, for logging). Once :math:`c_t` is 0 (the end of its
    decay) neither network is run: ``loss_transfer_kl`` is 0 and ``transfer_kl`` NaN (not
    measured). The two passes, the policy's second and the reference's, halved the agent
    steps/s of a Pong run (103 against 213), and the penalty they compute weighs nothing then;
    with ``reuse_logits`` only the reference's runs.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from tensordict.nn import TensorDictModule
        >>> from torch import nn
        >>> from torch.distributions import Categorical
        >>> from torchrl.modules import ProbabilisticActor
        >>> from torchrl_saev.objectives import TransferKLLoss
        >>> actor = ProbabilisticActor(
        ...     TensorDictModule(nn.Linear(4, 3), in_keys=["observation"], out_keys=["logits"]),
        ...     in_keys=["logits"], distribution_class=Categorical)
        >>> loss = TransferKLLoss(actor, kl_coeff=0.5)
        >>> loss.set_reference()  # the policy as it is now is pi_0
        >>> batch = TensorDict({"observation": torch.randn(8, 4)}, [8])
        >>> float(loss(batch)["loss_transfer_kl"])  # no move yet: no penalty
        0.0
        >>> with torch.no_grad():
        ...     actor.module[0].module.bias.add_(torch.tensor([1.0, 0.0, -1.0]))
        >>> out = loss(batch)
        >>> bool(out["loss_transfer_kl"] > 0)
        True
        >>> out["loss_transfer_kl"].backward()
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable tensordict keys, set with ``loss.set_keys(name=key)``.

        Attributes:
            logits: where the actor writes its logits. Defaults to ``"logits"``.
        """

        logits: NestedKey = "logits"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    _schedulable_buffers = frozenset({"kl_coeff"})

    #: the adapted coefficient's bounds
    ADAPTED_RANGE = (1e-8, 1e8)

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        *,
        kl_coeff: float = 1.0,
        kl_target: float | None = None,
        increment: float = 2.0,
        decrement: float = 0.5,
        reuse_logits: bool = False,
    ):
        if kl_coeff < 0:
            raise ValueError(f"TransferKLLoss: kl_coeff must be >= 0, got {kl_coeff}")
        if kl_target is not None and not (kl_target > 0 and kl_coeff > 0):
            raise ValueError(
                f"TransferKLLoss: kl_target={kl_target} needs kl_target > 0 and a starting "
                f"kl_coeff > 0, got kl_coeff={kl_coeff}"
            )
        if increment < 1 or decrement > 1:
            raise ValueError(
                f"TransferKLLoss: increment must be >= 1 and decrement <= 1, got "
                f"{increment} and {decrement}"
            )
        super().__init__()
        self.kl_target = kl_target
        self.increment, self.decrement = increment, decrement
        self.reuse_logits = reuse_logits
        self.actor_network = actor_network
        # a module of its own, not a parameter of the loss: the optimizer must not see it
        self._reference = [copy.deepcopy(actor_network).requires_grad_(False)]
        self.register_coeff_buffer("kl_coeff", kl_coeff)

    @property
    def functional(self) -> bool:
        return False

    @property
    def in_keys(self) -> list[NestedKey]:
        return list(self.actor_network.in_keys)

    @property
    def out_keys(self) -> list[str]:
        return ["loss_transfer_kl", "transfer_kl"]

    @property
    def reference(self) -> ProbabilisticTensorDictSequential:
        return self._reference[0]

    def set_reference(self, state: Mapping[str, torch.Tensor] | None = None) -> None:
        """:math:`\\pi_0` becomes the actor as it is now, or the state ``state`` (one that
        :meth:`reference_state` returned, e.g. from a checkpoint)."""
        source = self.actor_network.state_dict() if state is None else state
        self.reference.load_state_dict(source)

    def reference_state(self) -> dict[str, torch.Tensor]:
        return {k: v.detach().clone() for k, v in self.reference.state_dict().items()}

    def _logits(self, network, tensordict: TensorDictBase) -> torch.Tensor:
        out = network(tensordict.select(*self.in_keys).copy())
        return out.get(self.tensor_keys.logits)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if not self.kl_coeff:
            zero = torch.zeros((), device=self.kl_coeff.device)
            return TensorDict(
                {"loss_transfer_kl": zero, "transfer_kl": torch.full_like(zero, float("nan"))},
                batch_size=[],
            )
        with torch.no_grad():
            reference_logp = self._logits(self.reference, tensordict).log_softmax(-1)
        logits = stored_logits(tensordict, self.tensor_keys.logits) if self.reuse_logits else None
        if logits is None:
            logits = self._logits(self.actor_network, tensordict)
        logp = logits.log_softmax(-1)
        kl = (reference_logp.exp() * (reference_logp - logp)).sum(-1).mean()
        # a copy: the adaptation below changes the buffer in place, which backward needs
        penalty = self.kl_coeff.clone() * kl
        if self.kl_target is not None and self.training:
            self._adapt(float(kl))
        return TensorDict({"loss_transfer_kl": penalty, "transfer_kl": kl.detach()}, batch_size=[])

    def _adapt(self, kl: float) -> None:
        if kl > 1.5 * self.kl_target:
            factor = self.increment
        elif kl < self.kl_target / 1.5:
            factor = self.decrement
        else:
            return
        low, high = self.ADAPTED_RANGE
        self.kl_coeff = min(high, max(low, float(self.kl_coeff) * factor))
