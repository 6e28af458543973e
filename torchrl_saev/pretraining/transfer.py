"""Transfer of a pre-trained network into the A3C learner's network (the paper's theta <- theta_s).

Two modes, the paper's:

- ``"all"``: conv1-3, fc1, fc2 and fc3. fc3 is copied only when the value head
  was pre-trained ([SL+V], [SL+V+AE]); after [SL] or [AE] it keeps its fresh
  initialisation (and fc2 too after [AE], which does not train it), with a
  warning.
- ``"no_fc"``: conv1-3 and fc1; fc2 and fc3 keep their fresh initialisation.

After pre-training without the value term ([SL]), the supervised loss alone drives
fc2 towards a near-deterministic policy (~97% training accuracy on Pong within a
few thousand updates), which A3C's entropy bonus and advantages then have to undo.
The authors' code (``a3c/game_ac_network.py``, ``load_transfer_model``) therefore
rescales a transferred fc2 before A3C starts: its weights divided by their largest
absolute value, its bias by its own. :func:`normalize_fc2` does the same;
``normalize_fc2="auto"`` applies it exactly when the authors' code did: fc2 was
transferred and the value head was not pre-trained.
"""

from __future__ import annotations

import logging
import os
import warnings
from collections.abc import Mapping
from typing import Any

import torch

from torchrl_saev.artefacts.checkpoint_digest import read_verified
from torchrl_saev.models import TRUNK_LAYERS, A3CModules, A3CNetwork
from torchrl_saev.return_space import ReturnSpace

logger = logging.getLogger(__name__)

TRANSFER_LAYERS = {
    "all": ("conv1", "conv2", "conv3", "fc1", "fc2", "fc3"),
    "no_fc": ("conv1", "conv2", "conv3", "fc1"),
}


NORMALIZE_FC2 = ("auto", True, False)


class TransferError(ValueError):
    """A pre-trained checkpoint that does not fit the network it is copied into."""


def transfer_layers(mode: str, pretrain_info: Mapping[str, Any]) -> tuple[str, ...]:
    """The layers ``mode`` copies from a checkpoint whose ``"pretrain"`` entry is ``pretrain_info``.

    Heads that the pre-training did not train (``pretrain_info["policy_trained"]``,
    ``pretrain_info["value_trained"]``) are left out of ``"all"``.
    """
    if mode not in TRANSFER_LAYERS:
        raise ValueError(f"unknown transfer mode {mode!r}; expected one of {list(TRANSFER_LAYERS)}")
    layers = TRANSFER_LAYERS[mode]
    skipped = [
        head
        for head, key in (("fc2", "policy_trained"), ("fc3", "value_trained"))
        if head in layers and not pretrain_info.get(key, True)
    ]
    if skipped:
        name = pretrain_info.get("name", "?")
        message = (
            f"transfer {mode!r}: {', '.join(skipped)} not pre-trained by [{name}], "
            "kept freshly initialised"
        )
        warnings.warn(message, stacklevel=3)
    return tuple(layer for layer in layers if layer not in skipped)


def _network_state(checkpoint: Mapping[str, Any]) -> Mapping[str, torch.Tensor]:
    if "network" not in checkpoint:
        raise TransferError(
            f"not a pre-training checkpoint: no 'network' entry (keys: {sorted(checkpoint)})"
        )
    return checkpoint["network"]


def _check_input(network: A3CNetwork, checkpoint: Mapping[str, Any]) -> None:
    """84 and 88 inputs both give an 11x11x64 feature map, so only the recorded
    input size tells the weights apart: conv1 would see frames of another scale."""
    trunk = network.trunk
    size = checkpoint.get("input_size", trunk.input_size)
    if size != trunk.input_size:
        raise TransferError(
            f"layer conv1: checkpoint trained on input {(trunk.frame_stack, size, size)}, "
            f"the network takes {(trunk.frame_stack, trunk.input_size, trunk.input_size)}"
        )


def stored_return_space(checkpoint: Mapping[str, Any]) -> ReturnSpace | None:
    """The return space the checkpoint's value head learned, or ``None`` when it learned
    none (the value term was off) or the checkpoint predates the record of it."""
    if not checkpoint.get("pretrain", {}).get("value_trained", True):
        return None
    if "return_space" in checkpoint:
        return ReturnSpace.from_dict(checkpoint["return_space"])
    key = checkpoint.get("key")
    if isinstance(key, Mapping) and isinstance(key.get("returns"), Mapping):
        return ReturnSpace.from_dict(key["returns"])  # written before "return_space" was
    return None


def check_return_space(checkpoint: Mapping[str, Any], learner: ReturnSpace) -> None:
    """Refuses a checkpoint whose value head learned returns in another space than
    ``learner``'s (the A3C critic would start on another scale), naming both."""
    trained = stored_return_space(checkpoint)
    if trained is not None and trained != learner:
        raise TransferError(
            f"the pre-trained value head learned {trained.describe()}, this run's learner "
            f"uses {learner.describe()}: pre-train with this run's algo and loss settings "
            "(the cache picks the matching one), or without the value term"
        )


def normalize_fc2(network: A3CNetwork) -> tuple[float, float]:
    """Divides fc2's weight by its largest absolute value and its bias by its own, in place.

    Returns the two divisors. A bias that is all zeros is left as it is (the
    authors' division would turn it into NaNs).
    """
    fc2 = network.layer("fc2")
    with torch.no_grad():
        weight_scale = float(fc2.weight.abs().max())
        bias_scale = float(fc2.bias.abs().max())
        if weight_scale > 0:
            fc2.weight.div_(weight_scale)
        if bias_scale > 0:
            fc2.bias.div_(bias_scale)
    return weight_scale, bias_scale


def wants_fc2_normalized(
    setting: str | bool, copied: list[str] | tuple[str, ...], pretrain_info: Mapping[str, Any]
) -> bool:
    """Whether ``transfer.normalize_fc2`` (``"auto"``, ``True`` or ``False``) rescales fc2
    after the layers ``copied`` were transferred from a pre-training ``pretrain_info``."""
    if setting not in NORMALIZE_FC2:
        raise ValueError(f"transfer.normalize_fc2={setting!r}; expected one of auto, true, false")
    if "fc2" not in copied:
        if setting is True:
            logger.warning("transfer.normalize_fc2=true: fc2 was not transferred, nothing rescaled")
        return False
    if setting == "auto":
        return not pretrain_info.get("value_trained", True)
    return bool(setting)


def load_pretrained(
    modules: A3CModules | A3CNetwork,
    checkpoint: str | os.PathLike | Mapping[str, Any],
    mode: str = "all",
    normalize: str | bool = "auto",
    return_space: ReturnSpace | None = None,
) -> list[str]:
    """Copies the pre-trained layers of ``checkpoint`` into ``modules``' network.

    Args:
        modules: the learner's :class:`~torchrl_saev.models.A3CModules` or
            :class:`~torchrl_saev.models.A3CNetwork`; copied into in place.
        checkpoint: a path to a checkpoint written by
            :func:`torchrl_saev.pretrain.run_pretraining` (its digest checked,
            :func:`~torchrl_saev.artefacts.checkpoint_digest.read_verified`), or that
            checkpoint loaded.
        mode: ``"all"`` or ``"no_fc"`` (see the module docstring).
        normalize: rescale fc2 after copying it (:func:`normalize_fc2`): ``"auto"``
            when the value head was not pre-trained (the authors' rule), or ``True`` /
            ``False``.
        return_space: the learner's; a checkpoint whose value head learned returns in
            another space is refused (:func:`check_return_space`). ``None``: not checked.

    Returns:
        The names of the layers copied, e.g. ``["conv1", "conv2", "conv3", "fc1"]``.

    Raises:
        CheckpointError: the file ``checkpoint`` cannot be read or its content is not the
            one its digest records.
        TransferError: a layer of the checkpoint is missing or has another shape
            than the network's (another game's number of actions, another input
            size or another network), naming the layer and both shapes; or a value
            head pre-trained in another return space than ``return_space``.

    Examples:
        >>> import warnings
        >>> from torchrl_saev.models import make_a3c_modules
        >>> source, target = make_a3c_modules(9), make_a3c_modules(9)
        >>> ckpt = {"network": source.network.state_dict(),
        ...         "pretrain": {"name": "SL", "value_trained": False}}
        >>> with warnings.catch_warnings():
        ...     warnings.simplefilter("ignore")
        ...     load_pretrained(target, ckpt, "all")
        ['conv1', 'conv2', 'conv3', 'fc1', 'fc2']
    """
    network = modules.network if isinstance(modules, A3CModules) else modules
    if not isinstance(network, A3CNetwork):
        raise TypeError(f"load_pretrained expects A3CModules or A3CNetwork, got {type(modules)}")
    if not isinstance(checkpoint, Mapping):
        checkpoint = read_verified(checkpoint)
    source = _network_state(checkpoint)
    _check_input(network, checkpoint)
    if return_space is not None:
        check_return_space(checkpoint, return_space)
    info = checkpoint.get("pretrain", {})
    layers = transfer_layers(mode, info)
    rescale = wants_fc2_normalized(normalize, layers, info)
    # check every layer before copying any, so a mismatch leaves the network untouched
    pairs = []
    for layer in layers:
        for name, param in network.layer(layer).named_parameters():
            key = f"{'trunk.' if layer in TRUNK_LAYERS else ''}{layer}.{name}"
            if key not in source:
                raise TransferError(f"layer {layer}: checkpoint has no {key!r}")
            if source[key].shape != param.shape:
                raise TransferError(
                    f"layer {layer}: checkpoint {key} has shape {tuple(source[key].shape)}, "
                    f"the network expects {tuple(param.shape)} "
                    f"(checkpoint game {checkpoint.get('game', '?')}, "
                    f"{checkpoint.get('num_actions', '?')} actions, "
                    f"input {checkpoint.get('input_size', '?')})"
                )
            pairs.append((param, source[key]))
    with torch.no_grad():
        for param, value in pairs:
            param.copy_(value)
    logger.info("transferred %s (mode %r)", ", ".join(layers), mode)
    if rescale:
        weight_scale, bias_scale = normalize_fc2(network)
        logger.info(
            "rescaled fc2 as the authors did: weight / %.4g, bias / %.4g", weight_scale, bias_scale
        )
    return list(layers)
