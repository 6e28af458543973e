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

from torchrl_saev.objectives.common import like_value

#: ``reconstruction_reduction``: per sample, the mean or the sum of the squared errors
REDUCTIONS = ("mean", "sum")
#: ``value_loss``: the paper's squared error, or only the overestimates (the authors' code)
VALUE_LOSSES = ("squared", "overestimate")


class SAEVLoss(LossModule):
    r"""Pre-training loss on human demonstrations: [SL], [SL+V], [SL+V+AE] and [AE].

    The paper's equation 7 blends a supervised, an autoencoder and a value loss
    on one network (shared trunk ``F``; heads ``W_s`` = fc2, ``W_v`` = fc3 and
    the decoder ``W_ae``):

    .. math::
        L^{saev} = c_s\, L^{saev}_s(W_s F x_i, y_i) + c_{ae}\, L^{saev}_{ae}(W_{ae} F x_i, x_i)
                 + c_v\, L^{saev}_v(W_v F x_i, x_i) + L_{2}

    with the coefficients ``supervised_coeff`` :math:`c_s`, ``reconstruction_coeff``
    :math:`c_{ae}` and ``value_coeff`` :math:`c_v` (the paper gives none: 1), and,
    over a minibatch of ``B`` demonstration states (action ``a``, return ``G``):

    - supervised, without the value term ([SL]):
      :math:`\frac{1}{B}\sum -\log \pi(a|s)`;
    - supervised, with the value term ([SL+V], [SL+V+AE]): the SIL policy loss
      :math:`\frac{1}{B}\sum -\log \pi(a|s)\,(G - V(s))_+` with the weight
      stopped. It is averaged over the whole batch (not over the samples with
      ``G > V`` as SIL does), as the authors' pre-training code did. The weight
      applies whenever the value term is on, even with ``value_coeff=0``;
    - value: :math:`\frac{1}{B}\sum \tfrac12 (G - V(s))^2`, with no :math:`(\cdot)_+`
      (the paper, ``IMPLEMENTATION_NOTES.md``). With ``value_loss="overestimate"`` it is
      :math:`\frac{1}{B}\sum \tfrac12 (V(s) - G)_+^2`, only values above the return
      penalised, as the authors' pre-training code did (``pretrain/network.py``, tag
      A3C-ALA2019); the :math:`(G - V)_+` weight of the supervised term is unchanged;
    - reconstruction: :math:`\frac{1}{B}\sum \frac{1}{2N} \lVert D(F x) - x/255 \rVert^2`,
      the squared error averaged over the ``N`` inputs of a sample (pixels and
      stacked frames, 4 x 88 x 88 = 30,976), as the authors' code did. With
      ``reconstruction_reduction="sum"`` (earlier versions of this library) it is
      summed instead, :math:`\frac{1}{B}\sum \tfrac12 \lVert D(F x) - x/255 \rVert^2`,
      ``N`` times larger;
    - L2: :math:`\lambda \cdot \tfrac12 \sum \lVert W \rVert^2` over the weights
      (not biases) of the trained layers, TensorFlow's ``tf.nn.l2_loss``
      convention, :math:`\lambda` = ``l2_coeff``. By default these are conv1-3 and
      fc1 (every variant trains the trunk), plus the policy head when the
      supervised term is on and the value head when the value term is on; never
      the decoder. So [AE] puts no L2 on fc2/fc3, which it does not train, and
      [SL] none on fc3.

    A coefficient ``None`` turns its term off, as TorchRL's
    ``A2CLoss(critic_coeff=None)``: the term's inputs are not read and its
    ``loss_*`` entry is absent; [SL] is ``value_coeff=None,
    reconstruction_coeff=None`` and [AE] ``supervised_coeff=None, value_coeff=None``.

    ``G`` is read precomputed from the ``"return"`` entry; it must be in the
    space the value head predicts (transformed by ``h`` when the A3C learner that
    will receive the network uses the transformed Bellman operator).

    Every ``loss_*`` entry already carries its coefficient, so the quantity to
    minimise is their sum. ``accuracy`` (argmax of the logits against the human
    action, over the batch) is returned, detached, whenever the supervised term
    is on.

    Args:
        actor_network: ``pixels -> hidden, logits`` with a distribution over the
            action, as ``make_a3c_modules(...).actor``. Run first: the critic and
            the decoder read its ``hidden`` features.
        critic_network: ``hidden -> state_value``, as ``make_a3c_modules(...).critic``;
            required when the value term is on.
        decoder: ``hidden -> reconstruction``, as
            :func:`~torchrl_saev.models.decoder.make_decoder`; required when the
            reconstruction term is on.

    Keyword Args:
        supervised_coeff: :math:`c_s`, or ``None`` for no supervised term.
        value_coeff: :math:`c_v`, or ``None`` for no value term (and no
            :math:`(G - V)_+` weight on the supervised one). The authors' code used
            0.01 in [SL+V] and 0.005 in [SL+V+AE] (``IMPLEMENTATION_NOTES.md`` says
            0.5 for [SL+V]), both with ``value_loss="overestimate"``.
        reconstruction_coeff: :math:`c_{ae}`, or ``None`` for no autoencoder term.
        l2_coeff: :math:`\lambda` (Table 2: 1e-5), or ``None`` for no ``loss_l2``.
        l2_modules: modules whose weights (parameters with two or more
            dimensions) are L2-regularised, instead of the default above.
        reduction: how the per-sample terms are reduced over the batch, as in
            TorchRL's losses: ``"mean"`` (the :math:`\frac1B\sum` above), ``"sum"``,
            or ``"none"`` (``loss_supervised``, ``loss_value`` and
            ``loss_reconstruction`` shaped ``[B]``). ``loss_l2`` is a property of
            the weights, not of the samples, and is never reduced.
        reconstruction_reduction: how a sample's squared reconstruction error is
            reduced over its pixels and stacked frames (another axis than
            ``reduction``'s): ``"mean"`` (the authors' code) or ``"sum"`` (earlier
            versions of this library).
        value_loss: ``"squared"`` (the paper) or ``"overestimate"`` (the authors' code:
            only :math:`V > G` is penalised).

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_saev.models import make_a3c_modules
        >>> from torchrl_saev.models.decoder import make_decoder
        >>> from torchrl_saev.objectives import SAEVLoss
        >>> modules = make_a3c_modules(num_actions=9)
        >>> loss = SAEVLoss(modules.actor, modules.critic, make_decoder(modules),
        ...                 value_coeff=0.005, value_loss="overestimate")  # as the authors ran it
        >>> batch = TensorDict({
        ...     "pixels": torch.randint(0, 256, (3, 4, 88, 88), dtype=torch.uint8),
        ...     "action": torch.tensor([0, 4, 8]),
        ...     "return": torch.tensor([[1.0], [0.5], [2.0]]),
        ... }, [3])
        >>> out = loss(batch)
        >>> sorted(out.keys())
        ['accuracy', 'loss_l2', 'loss_reconstruction', 'loss_supervised', 'loss_value']
        >>> sum(v for k, v in out.items() if k.startswith("loss_")).backward()
        >>> supervised_only = SAEVLoss(modules.actor, value_coeff=None, reconstruction_coeff=None)
        >>> supervised_only.in_keys
        ['pixels', 'action']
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
    _schedulable_buffers = frozenset(
        {"supervised_coeff", "value_coeff", "reconstruction_coeff", "l2_coeff"}
    )
    _reductions = ("mean", "sum", "none")

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        critic_network: TensorDictModule | None = None,
        decoder: TensorDictModule | None = None,
        *,
        supervised_coeff: float | None = 1.0,
        value_coeff: float | None = 1.0,
        reconstruction_coeff: float | None = 1.0,
        l2_coeff: float | None = 1e-5,
        l2_modules: Iterable[nn.Module] | None = None,
        reduction: str = "mean",
        reconstruction_reduction: str = "mean",
        value_loss: str = "squared",
    ) -> None:
        if supervised_coeff is None and value_coeff is None and reconstruction_coeff is None:
            raise ValueError(
                "SAEVLoss needs at least one term: supervised_coeff, value_coeff and "
                "reconstruction_coeff are all None"
            )
        if value_coeff is not None and critic_network is None:
            raise ValueError(
                "SAEVLoss: the value term (value_coeff not None) needs a critic_network "
                "(hidden -> state_value)"
            )
        if reconstruction_coeff is not None and decoder is None:
            raise ValueError(
                "SAEVLoss: the reconstruction term (reconstruction_coeff not None) needs a "
                "decoder (hidden -> reconstruction)"
            )
        if reduction not in self._reductions:
            raise ValueError(
                f"SAEVLoss: reduction={reduction!r}, expected one of {self._reductions}"
            )
        if reconstruction_reduction not in REDUCTIONS:
            raise ValueError(
                f"SAEVLoss: reconstruction_reduction={reconstruction_reduction!r}, "
                f"expected one of {REDUCTIONS}"
            )
        if value_loss not in VALUE_LOSSES:
            raise ValueError(f"SAEVLoss: value_loss={value_loss!r}, expected one of {VALUE_LOSSES}")
        super().__init__()
        self.actor_network = actor_network
        self.critic_network = critic_network
        self.decoder = decoder
        self.reduction = reduction
        self.reconstruction_reduction = reconstruction_reduction
        self.value_loss = value_loss
        self.register_coeff_buffer("supervised_coeff", supervised_coeff)
        self.register_coeff_buffer("value_coeff", value_coeff)
        self.register_coeff_buffer("reconstruction_coeff", reconstruction_coeff)
        self.register_coeff_buffer("l2_coeff", l2_coeff)
        self._l2_modules = None if l2_modules is None else list(l2_modules)

    @property
    def in_keys(self) -> list[NestedKey]:
        keys = [*self.actor_network.in_keys]
        if self.supervised_coeff is not None:
            keys.append(self.tensor_keys.action)
        if self.value_coeff is not None:
            keys.append(self.tensor_keys.returns)
        if self.reconstruction_coeff is not None:
            keys.append(self.tensor_keys.pixels)
        return list(dict.fromkeys(keys))

    @property
    def out_keys(self) -> list[str]:
        keys = []
        if self.supervised_coeff is not None:
            keys += ["loss_supervised", "accuracy"]
        if self.value_coeff is not None:
            keys.append("loss_value")
        if self.reconstruction_coeff is not None:
            keys.append("loss_reconstruction")
        if self.l2_coeff is not None:
            keys.append("loss_l2")
        return keys

    def regularised_weights(self) -> list[nn.Parameter]:
        """The parameters the L2 term penalises (see the class docstring)."""
        if self._l2_modules is not None:
            modules = self._l2_modules
        else:
            modules = list(self._trunk_modules())
            if self.supervised_coeff is not None:
                modules.append(self.actor_network)
            if self.value_coeff is not None:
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
        if self.value_coeff is not None:
            self.critic_network(tensordict)
            value = tensordict.get(self.tensor_keys.value)
            target = self._returns(tensordict, value)
            error = (target - value).squeeze(-1)
            fitted = error if self.value_loss == "squared" else (-error).clamp_min(0.0)
            out["loss_value"] = self.value_coeff * self._reduce_loss(0.5 * fitted.pow(2))
            weight = error.detach().clamp_min(0.0)
        if self.supervised_coeff is not None:
            action = tensordict.get(self.tensor_keys.action)
            cross_entropy = -dist.log_prob(action)
            if weight is not None:
                cross_entropy = cross_entropy * weight
            out["loss_supervised"] = self.supervised_coeff * self._reduce_loss(cross_entropy)
            logits = tensordict.get(self.tensor_keys.logits)
            out["accuracy"] = (logits.argmax(-1) == action).float().mean().detach()
        if self.reconstruction_coeff is not None:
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
            out["loss_reconstruction"] = self.reconstruction_coeff * self._reduce_loss(
                0.5 * per_sample
            )
        if self.l2_coeff is not None:
            squares = sum(w.pow(2).sum() for w in self.regularised_weights())
            out["loss_l2"] = self.l2_coeff * 0.5 * squares
        return TensorDict(out, batch_size=[])

    def _returns(self, tensordict: TensorDictBase, value: torch.Tensor) -> torch.Tensor:
        target = tensordict.get(self.tensor_keys.returns, None)
        if target is None:
            raise KeyError(
                f"SAEVLoss: the value term needs the demonstration return under "
                f"{self.tensor_keys.returns!r}; the batch has {list(tensordict.keys())}"
            )
        return like_value(target, value, key=self.tensor_keys.returns, loss="SAEVLoss")
