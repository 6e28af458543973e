"""A supervised term on the human demonstrations during RL (beyond the paper)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import ProbabilisticTensorDictSequential
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from torchrl_saev.objectives.common import stored_logits


class DemoSupervisedLoss(LossModule):
    r"""The negative log-likelihood of the demonstrators' actions, on the demonstration
    transitions of a batch from the replay memory D, as DAPG's behaviour-cloning term
    (Rajeswaran et al. 2018) keeps RL near the demonstrations with a decaying weight:

    .. math::
        L^{demo} = c_t\, \frac{\sum_i d_i \, \big(-\log \pi_\theta(a_i|s_i)\big)}
            {\max\big(1, \sum_i d_i\big)}

    with :math:`d_i = 1` for a demonstration transition (the ``is_demo`` flag that
    :class:`~torchrl_saev.replay.SILMemory` stores) and 0 for the agent's own.
    :math:`c_t` is the buffer ``demo_coeff``, which a schedule anneals
    (``transfer.demo_coeff`` and ``transfer.demo_decay_steps``). Added to the SIL
    learner's minibatches, whose samples hold demonstrations in the share D does, its
    weight falls further as the agent's episodes fill D.

    Args:
        actor_network: the policy, a :class:`~tensordict.nn.ProbabilisticTensorDictSequential`
            whose distribution has ``logits`` (a categorical policy).

    Keyword Args:
        demo_coeff: :math:`c`, the starting coefficient (``>= 0``).
        reuse_logits: read the batch's ``logits`` when a loss earlier in the same update
            wrote them with their graph from this same actor (as
            :class:`~torchrl_saev.objectives.SILLoss` does) instead of running the policy
            on the demonstration rows again; the loss and its gradients are the same. Only
            the caller knows that the earlier loss ran this actor, hence off by default.

    ``forward`` returns ``loss_demo_supervised`` (:math:`L^{demo}`), ``demo_nll`` (the
    unscaled, detached mean on the demonstrations; NaN when the batch has none) and
    ``demo_count``. The policy runs on the demonstration rows only, and not at all once
    :math:`c_t` is 0.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from tensordict.nn import TensorDictModule
        >>> from torch import nn
        >>> from torch.distributions import Categorical
        >>> from torchrl.modules import ProbabilisticActor
        >>> from torchrl_saev.objectives import DemoSupervisedLoss
        >>> actor = ProbabilisticActor(
        ...     TensorDictModule(nn.Linear(4, 3), in_keys=["observation"], out_keys=["logits"]),
        ...     in_keys=["logits"], distribution_class=Categorical)
        >>> loss = DemoSupervisedLoss(actor, demo_coeff=0.5)
        >>> batch = TensorDict({
        ...     "observation": torch.randn(8, 4),
        ...     "action": torch.randint(3, (8,)),
        ...     "is_demo": torch.tensor([True, False] * 4),
        ... }, [8])
        >>> out = loss(batch)
        >>> int(out["demo_count"])
        4
        >>> out["loss_demo_supervised"].backward()
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable tensordict keys, set with ``loss.set_keys(name=key)``.

        Attributes:
            action: the action taken. Defaults to ``"action"``.
            is_demo: whether a transition is a demonstration's. Defaults to ``"is_demo"``.
            logits: where the actor writes its logits. Defaults to ``"logits"``.
        """

        action: NestedKey = "action"
        is_demo: NestedKey = "is_demo"
        logits: NestedKey = "logits"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    _schedulable_buffers = frozenset({"demo_coeff"})

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        *,
        demo_coeff: float = 1.0,
        reuse_logits: bool = False,
    ):
        if demo_coeff < 0:
            raise ValueError(f"DemoSupervisedLoss: demo_coeff must be >= 0, got {demo_coeff}")
        super().__init__()
        self.actor_network = actor_network
        self.reuse_logits = reuse_logits
        self.register_coeff_buffer("demo_coeff", demo_coeff)

    @property
    def functional(self) -> bool:
        return False

    @property
    def in_keys(self) -> list[NestedKey]:
        return [*self.actor_network.in_keys, self.tensor_keys.action, self.tensor_keys.is_demo]

    @property
    def out_keys(self) -> list[str]:
        return ["loss_demo_supervised", "demo_nll", "demo_count"]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        is_demo = tensordict.get(self.tensor_keys.is_demo).reshape(-1).bool()
        count = is_demo.sum()
        zero = torch.zeros((), device=self.demo_coeff.device)
        if not self.demo_coeff or not count:
            nll = torch.full_like(zero, float("nan"))
            return self._out(zero, nll, count)
        key = self.tensor_keys.logits
        stored = stored_logits(tensordict, key) if self.reuse_logits else None
        demos = tensordict[is_demo]
        if stored is not None:
            logits = stored.reshape(is_demo.shape[0], -1)[is_demo]
        else:
            logits = self.actor_network(demos.select(*self.actor_network.in_keys).copy()).get(key)
        logp = logits.log_softmax(-1)
        action = demos.get(self.tensor_keys.action).reshape(-1, 1).long()
        nll = -logp.gather(-1, action).mean()
        return self._out(self.demo_coeff * nll, nll.detach(), count)

    @staticmethod
    def _out(loss: torch.Tensor, nll: torch.Tensor, count: torch.Tensor) -> TensorDict:
        return TensorDict(
            {"loss_demo_supervised": loss, "demo_nll": nll, "demo_count": count.float()},
            batch_size=[],
        )
