"""load_pretrained copies exactly the named layers, and refuses checkpoints that don't fit."""

from __future__ import annotations

import warnings

import pytest
import torch

from torchrl_saev.checkpoint import save_checkpoint
from torchrl_saev.models import LAYER_NAMES, make_a3c_modules
from torchrl_saev.transfer import TransferError, load_pretrained

SIZE = 8  # conv1 -> 2, conv2/conv3 -> 1: a tiny network with the paper's layers


def checkpoint(num_actions=3, input_size=SIZE, value_trained=True, policy_trained=True, seed=1):
    torch.manual_seed(seed)
    source = make_a3c_modules(num_actions, input_size=input_size)
    return {
        "network": source.network.state_dict(),
        "game": "MsPacman",
        "num_actions": num_actions,
        "input_size": input_size,
        "pretrain": {
            "name": "SL+V",
            "value_trained": value_trained,
            "policy_trained": policy_trained,
        },
    }


def layer_state(network, layer):
    return {k: v.clone() for k, v in network.layer(layer).state_dict().items()}


def assert_layers(network, before, ckpt, copied):
    for layer in LAYER_NAMES:
        prefix = f"trunk.{layer}." if layer.startswith(("conv", "fc1")) else f"{layer}."
        for name, value in network.layer(layer).state_dict().items():
            expected = ckpt["network"][prefix + name] if layer in copied else before[layer][name]
            assert torch.equal(value, expected), (layer, name)


@pytest.mark.parametrize(
    "mode,value_trained,copied",
    [
        ("all", True, LAYER_NAMES),
        ("no_fc", True, ("conv1", "conv2", "conv3", "fc1")),
        ("no_fc", False, ("conv1", "conv2", "conv3", "fc1")),
    ],
)
def test_copies_exactly_the_named_layers(mode, value_trained, copied):
    torch.manual_seed(0)
    target = make_a3c_modules(3, input_size=SIZE)
    before = {layer: layer_state(target.network, layer) for layer in LAYER_NAMES}
    ckpt = checkpoint(value_trained=value_trained)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no head is skipped here: no warning
        assert load_pretrained(target, ckpt, mode) == list(copied)
    assert_layers(target.network, before, ckpt, copied)


def test_fc3_skipped_with_a_warning_when_value_untrained(tmp_path):
    torch.manual_seed(0)
    target = make_a3c_modules(3, input_size=SIZE)
    before = {layer: layer_state(target.network, layer) for layer in LAYER_NAMES}
    ckpt = checkpoint(value_trained=False)
    path = save_checkpoint(ckpt, tmp_path / "sl.pt")
    with pytest.warns(UserWarning, match="fc3 not pre-trained"):
        copied = load_pretrained(target.network, path, "all")  # a path and a bare network
    assert copied == ["conv1", "conv2", "conv3", "fc1", "fc2"]
    assert_layers(target.network, before, ckpt, copied)


def test_ae_checkpoint_keeps_both_heads_fresh():
    target = make_a3c_modules(3, input_size=SIZE)
    with pytest.warns(UserWarning, match="fc2, fc3 not pre-trained"):
        copied = load_pretrained(target, checkpoint(value_trained=False, policy_trained=False))
    assert copied == ["conv1", "conv2", "conv3", "fc1"]


def test_other_game_raises_naming_layer_and_shapes():
    target = make_a3c_modules(6, input_size=SIZE)
    before = layer_state(target.network, "conv1")
    with pytest.raises(TransferError, match=r"layer fc2: .*\(9, 512\).*\(6, 512\)"):
        load_pretrained(target, checkpoint(num_actions=9))
    # nothing copied when the check fails
    assert torch.equal(target.network.trunk.conv1.weight, before["weight"])
    # without the heads the other game's trunk fits
    assert load_pretrained(target, checkpoint(num_actions=9), "no_fc")[-1] == "fc1"


def test_other_input_size_raises():
    # 84 and 88 both give 11x11x64 features: only the recorded input size differs
    target = make_a3c_modules(3, input_size=88)
    ckpt = checkpoint(input_size=84)
    assert ckpt["network"]["trunk.fc1.weight"].shape == target.network.trunk.fc1.weight.shape
    with pytest.raises(TransferError, match=r"layer conv1: .*\(4, 84, 84\).*\(4, 88, 88\)"):
        load_pretrained(target, ckpt, "no_fc")
    # a size that changes the feature map fails on fc1's shape even without metadata
    ckpt = checkpoint(input_size=SIZE)
    del ckpt["input_size"]
    with pytest.raises(TransferError, match=r"layer fc1: .*\(512, 64\).*\(512, 7744\)"):
        load_pretrained(target, ckpt, "no_fc")


def test_other_network_and_mode_errors():
    target = make_a3c_modules(3, input_size=SIZE)
    with pytest.raises(TransferError, match="no 'network'"):
        load_pretrained(target, {"model": {}})
    with pytest.raises(TransferError, match="layer conv2: checkpoint has no 'trunk.conv2.weight'"):
        load_pretrained(
            target,
            {"network": {k: v for k, v in checkpoint()["network"].items() if "conv2" not in k}},
            "no_fc",
        )
    with pytest.raises(ValueError, match="unknown transfer mode 'fc'"):
        load_pretrained(target, checkpoint(), "fc")
