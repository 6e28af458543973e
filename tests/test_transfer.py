"""load_pretrained copies exactly the named layers, and refuses checkpoints that don't fit."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from torchrl_saev.artefacts.checkpoint import save_checkpoint
from torchrl_saev.models import LAYER_NAMES, make_a3c_modules
from torchrl_saev.pretraining.transfer import TransferError, load_pretrained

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
        # a path and a bare network; fc2 copied as is (its rescaling is tested below)
        copied = load_pretrained(target.network, path, "all", normalize=False)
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


def fc2_of(ckpt):
    return (ckpt["network"]["fc2.weight"].numpy(), ckpt["network"]["fc2.bias"].numpy())


def sl_checkpoint():
    """[SL]: the policy head trained, the value head not; a non-zero fc2 bias, as training
    leaves it (the fresh initialisation has a zero bias)."""
    ckpt = checkpoint(value_trained=False)
    ckpt["network"]["fc2.bias"] = torch.tensor([0.5, -2.0, 1.0])
    return ckpt


@pytest.mark.parametrize(
    "value_trained,setting,rescaled",
    [(False, "auto", True), (True, "auto", False), (True, True, True), (False, False, False)],
)
def test_fc2_rescaled_as_the_authors_did(value_trained, setting, rescaled, caplog):
    ckpt = sl_checkpoint() if not value_trained else checkpoint()
    ckpt["network"]["fc2.bias"] = torch.tensor([0.5, -2.0, 1.0])
    weight, bias = fc2_of(ckpt)
    target = make_a3c_modules(3, input_size=SIZE)
    with (
        caplog.at_level("INFO", logger="torchrl_saev.pretraining.transfer"),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore")  # fc3 is skipped after [SL]
        load_pretrained(target, ckpt, "all", normalize=setting)
    fc2 = target.network.fc2
    if rescaled:
        expected_weight = weight / np.abs(weight).max()
        expected_bias = np.array([0.25, -1.0, 0.5])
        assert np.abs(fc2.weight.detach().numpy()).max() == pytest.approx(1.0)
    else:
        expected_weight, expected_bias = weight, bias
    np.testing.assert_allclose(fc2.weight.detach().numpy(), expected_weight, rtol=1e-6)
    np.testing.assert_allclose(fc2.bias.detach().numpy(), expected_bias, rtol=1e-6)
    assert ("rescaled fc2" in caplog.text) == rescaled


def test_fc2_zero_bias_is_left_as_is():
    ckpt = checkpoint(value_trained=False)  # the fresh fc2 bias is all zeros
    target = make_a3c_modules(3, input_size=SIZE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        load_pretrained(target, ckpt, "all")
    assert torch.equal(target.network.fc2.bias, torch.zeros(3))
    assert target.network.fc2.weight.abs().max().item() == pytest.approx(1.0)


def test_fc2_not_rescaled_when_not_transferred():
    ckpt = sl_checkpoint()
    target = make_a3c_modules(3, input_size=SIZE)
    before = target.network.fc2.weight.detach().clone()
    load_pretrained(target, ckpt, "no_fc", normalize=True)
    assert torch.equal(target.network.fc2.weight, before)


def test_bad_normalize_setting():
    target = make_a3c_modules(3, input_size=SIZE)
    with pytest.raises(ValueError, match="transfer.normalize_fc2='yes'"):
        load_pretrained(target, checkpoint(), "all", normalize="yes")
