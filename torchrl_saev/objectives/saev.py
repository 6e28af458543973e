"""The pre-training loss of the paper: supervised, value and autoencoder terms (eq. 7)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import (
    ProbabilisticTensorDictSequential,
    TensorDictModule,
    TensorDictSequential,
)
from tensordict.utils import NestedKey
from torch import nn
from torchrl.objectives import LossModule

from torchrl_saev.objectives.tba3c import like_value

#: ``reconstruction_reduction``: per sample, the mean or the sum of the squared errors
REDUCTIONS = ("mean", "sum")


class SAEVLoss(LossModule):
    r"""Pre-training loss on human demonstrations: [SL], [SL+V], [SL+V+AE] and [AE].

    The paper's equation 7 blends a supervised, an autoencoder and a value loss
    on one network (shared trunk ``F``; heads ``W_s`` = fc2, ``W_v`` = fc3 and
    the decoder ``W_ae``):

    .. math::
        L^{saev} = L^{saev}_s(W_s F x_i, y_i) + L^{saev}_{ae}(W_{ae} F x_i, x_i)
                 + L^{saev}_v(W_v F x_i, x_i) + L_{2}

    with, over a minibatch of ``B`` demonstration states (action ``a``, return ``G``):

    - supervised, without the value head ([SL]):
      :math:`\frac{1}{B}\sum -\log \pi(a|s)`;
    - supervised, with the value head ([SL+V], [SL+V+AE]): the SIL policy loss
      :math:`\frac{1}{B}\sum -\log \pi(a|s)\,(G - V(s))_+` with the weight
      stopped. It is averaged over the whole batch (not over the samples with
      ``G > V`` as SIL does), as the authors' pre-training code did;
    - value: :math:`\frac{1}{B}\sum \tfrac12 (G - V(s))^2`, with no :math:`(\cdot)_+`;
    - reconstruction: :math:`\frac{1}{B}\sum \frac{1}{2N} \lVert D(F x) - x/255 \rVert^2`,
      the squared error averaged over the ``N`` inputs of a sample (pixels and
      stacked frames, 4 x 88 x 88 = 30,976), as the authors' code did. With
      ``reconstruction_reduction="sum"`` (earlier versions of this library) it is
      summed instead, :math:`\frac{1}{B}\sum \tfrac12 \lVert D(F x) - x/255 \rVert^2`,
      ``N`` times larger;
    - L2: :math:`\lambda \cdot \tfrac12 \sum \lVert W \rVert^2` over the weights
      (not biases) of the trained layers, TensorFlow's ``tf.nn.l2_loss``
      convention. By default these are conv1-3 and fc1 (every variant trains the
      trunk), plus the policy head when the supervised term is on and the value
      head when the value term is on; never the decoder. So [AE] puts no L2 on
      fc2/fc3, which it does not train, and [SL] none on fc3.

    ``G`` is read precomputed from the ``"return"`` entry; it must be in the
    space the value head predicts (transformed by ``h`` when the A3C learner that
    will receive the network uses the transformed Bellman operator).

    Every ``loss_*`` entry already carries its weight, so the quantity to
    minimise is their sum. ``accuracy`` (argmax of the logits against the human
    action) is returned, detached, whenever the supervised term is on.

    Args:
        actor_network: ``pixels -> hidden, logits`` with a distribution over the
            action, as ``make_a3c_modules(...).actor``. Run first: the critic and
            the decoder read its ``hidden`` features.
        critic_network: ``hidden -> state_value``, as ``make_a3c_modules(...).critic``.
        decoder: ``hidden -> reconstruction``, as
            :func:`~torchrl_saev.models.decoder.make_decoder`; required when
            ``reconstruction`` is on.

    Keyword Args:
        supervised: add the (weighted) cross-entropy on the human action.
        value: add the value loss; also weights the cross-entropy by ``(G - V)+``.
        reconstruction: add the autoencoder loss.
        supervised_weight, value_weight, reconstruction_weight: term weights. The
            paper gives none (1.0); the authors' code used a value weight of 0.5
            in [SL+V] and 0.005 in [SL+V+AE].
        reconstruction_reduction: how a sample's squared reconstruction error is
            reduced over its pixels and stacked frames: ``"mean"`` (the authors'
            code) or ``"sum"`` (earlier versions of this library).
        l2: L2 regularisation weight (Table 2: 1e-5).
        l2_modules: modules whose weights (parameters with two or more
            dimensions) are L2-regularised, instead of the default above.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_saev.models import make_a3c_modules
        >>> from torchrl_saev.models.decoder import make_decoder
        >>> from torchrl_saev.objectives.saev import SAEVLoss
        >>> modules = make_a3c_modules(num_actions=9)
        >>> loss = SAEVLoss(modules.actor, modules.critic, make_decoder(modules))
        >>> batch = TensorDict({
        ...     "pixels": torch.randint(0, 256, (3, 4, 88, 88), dtype=torch.uint8),
        ...     "action": torch.tensor([0, 4, 8]),
        ...     "return": torch.tensor([[1.0], [0.5], [2.0]]),
        ... }, [3])
        >>> out = loss(batch)
        >>> sorted(out.keys())
        ['accuracy', 'loss_l2', 'loss_reconstruction', 'loss_supervised', 'loss_value']
        >>> sum(v for k, v in out.items() if k.startswith("loss_")).backward()
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable tensordict keys (set with ``.set_keys(name=key)``).

        Attributes:
            action: the human action (an index). Defaults to ``"action"``.
            returns: the demonstration return ``G``. Defaults to ``"return"``.
            pixels: the uint8 frames, the reconstruction target. Defaults to ``"pixels"``.
            hidden: the trunk's features, written by the actor. Defaults to ``"hidden"``.
            logits: the policy logits, written by the actor. Defaults to ``"logits"``.
            value: the state value, written by the critic. Defaults to ``"state_value"``.
            reconstruction: the decoder's output. Defaults to ``"reconstruction"``.
        """

        action: NestedKey = "action"
        returns: NestedKey = "return"
        pixels: NestedKey = "pixels"
        hidden: NestedKey = "hidden"
        logits: NestedKey = "logits"
        value: NestedKey = "state_value"
        reconstruction: NestedKey = "reconstruction"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        critic_network: TensorDictModule | None = None,
        decoder: TensorDictModule | None = None,
        *,
        supervised: bool = True,
        value: bool = True,
        reconstruction: bool = True,
        supervised_weight: float = 1.0,
        value_weight: float = 1.0,
        reconstruction_weight: float = 1.0,
        reconstruction_reduction: str = "mean",
        l2: float = 1e-5,
        l2_modules: Iterable[nn.Module] | None = None,
    ):
        if not (supervised or value or reconstruction):
            raise ValueError("SAEVLoss needs at least one of supervised, value, reconstruction")
        if value and critic_network is None:
            raise ValueError("SAEVLoss(value=True) needs a critic_network (hidden -> state_value)")
        if reconstruction and decoder is None:
            raise ValueError(
                "SAEVLoss(reconstruction=True) needs a decoder (hidden -> reconstruction)"
            )
        if reconstruction_reduction not in REDUCTIONS:
            raise ValueError(
                f"SAEVLoss: reconstruction_reduction={reconstruction_reduction!r}, "
                f"expected one of {REDUCTIONS}"
            )
        super().__init__()
        self.actor_network = actor_network
        self.critic_network = critic_network
        self.decoder = decoder
        self.supervised = supervised
        self.value = value
        self.reconstruction = reconstruction
        self.reconstruction_reduction = reconstruction_reduction
        self.register_buffer("supervised_weight", torch.tensor(float(supervised_weight)))
        self.register_buffer("value_weight", torch.tensor(float(value_weight)))
        self.register_buffer("reconstruction_weight", torch.tensor(float(reconstruction_weight)))
        self.register_buffer("l2", torch.tensor(float(l2)))
        self._l2_modules = None if l2_modules is None else list(l2_modules)

    @property
    def in_keys(self) -> list[NestedKey]:
        keys = [*self.actor_network.in_keys]
        if self.supervised:
            keys.append(self.tensor_keys.action)
        if self.value:
            keys.append(self.tensor_keys.returns)
        if self.reconstruction:
            keys.append(self.tensor_keys.pixels)
        return list(dict.fromkeys(keys))

    @property
    def out_keys(self) -> list[str]:
        keys = []
        if self.supervised:
            keys += ["loss_supervised", "accuracy"]
        if self.value:
            keys.append("loss_value")
        if self.reconstruction:
            keys.append("loss_reconstruction")
        return [*keys, "loss_l2"]

    def regularised_weights(self) -> list[nn.Parameter]:
        """The parameters the L2 term penalises (see the class docstring)."""
        if self._l2_modules is not None:
            modules = self._l2_modules
        else:
            modules = list(self._trunk_modules())
            if self.supervised:
                modules.append(self.actor_network)
            if self.value:
                modules.append(self.critic_network)
        weights = {id(p): p for m in modules for p in m.parameters() if p.ndim >= 2}
        return list(weights.values())

    def _trunk_modules(self) -> Iterable[nn.Module]:
        """The actor's modules that write the shared features (the trunk)."""
        found = [
            m
            for m in self.actor_network.modules()
            if isinstance(m, TensorDictModule)
            and not isinstance(m, TensorDictSequential)  # a sequence also holds the heads
            and self.tensor_keys.hidden in m.out_keys
        ]
        if not found:
            raise ValueError(
                f"SAEVLoss: no module of the actor writes {self.tensor_keys.hidden!r}; "
                "pass l2_modules explicitly or set_keys(hidden=...)"
            )
        return found

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict = tensordict.copy()  # shallow: the networks' outputs stay out of the input
        # get_dist runs the trunk and policy head without drawing an action, so
        # the human action in the batch is not overwritten
        dist = self.actor_network.get_dist(tensordict)
        out = {}
        weight = None
        if self.value:
            self.critic_network(tensordict)
            value = tensordict.get(self.tensor_keys.value)
            target = self._returns(tensordict, value)
            error = target - value
            out["loss_value"] = self.value_weight * (0.5 * error.pow(2)).mean()
            weight = error.detach().clamp_min(0.0).squeeze(-1)
        if self.supervised:
            action = tensordict.get(self.tensor_keys.action)
            cross_entropy = -dist.log_prob(action)
            if weight is not None:
                cross_entropy = cross_entropy * weight
            out["loss_supervised"] = self.supervised_weight * cross_entropy.mean()
            logits = tensordict.get(self.tensor_keys.logits)
            out["accuracy"] = (logits.argmax(-1) == action).float().mean().detach()
        if self.reconstruction:
            self.decoder(tensordict)
            pixels = tensordict.get(self.tensor_keys.pixels)
            recon = tensordict.get(self.tensor_keys.reconstruction)
            if recon.shape != pixels.shape:
                raise ValueError(
                    f"SAEVLoss: reconstruction {tuple(recon.shape)} does not match "
                    f"{self.tensor_keys.pixels!r} {tuple(pixels.shape)}"
                )
            squared = (recon - pixels.to(recon.dtype) / 255.0).pow(2).flatten(1)
            if self.reconstruction_reduction == "mean":
                per_sample = squared.mean(-1)
            else:
                per_sample = squared.sum(-1)
            out["loss_reconstruction"] = self.reconstruction_weight * (0.5 * per_sample).mean()
        out["loss_l2"] = self.l2 * 0.5 * sum(w.pow(2).sum() for w in self.regularised_weights())
        return TensorDict(out, batch_size=[])

    def _returns(self, tensordict: TensorDictBase, value: torch.Tensor) -> torch.Tensor:
        target = tensordict.get(self.tensor_keys.returns, None)
        if target is None:
            raise KeyError(
                f"SAEVLoss(value=True) needs the demonstration return under "
                f"{self.tensor_keys.returns!r}; the batch has {list(tensordict.keys())}"
            )
        return like_value(target, value, key=self.tensor_keys.returns, loss="SAEVLoss")
