"""The paper's A3C network: shapes, SAME padding, initialisation, TorchRL wrappers."""

from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from torchrl_saev.models import LAYER_NAMES, A3CNetwork, make_a3c_modules
from torchrl_saev.models.same_padding import Conv2dSame, same_padding


@pytest.mark.parametrize(
    ("size", "kernel", "stride", "expected"),
    [
        (88, 8, 4, (2, 2)),
        (22, 4, 2, (1, 1)),
        (11, 3, 1, (1, 1)),
        (84, 8, 4, (2, 2)),
        (21, 4, 2, (1, 2)),
    ],
)
def test_same_padding_matches_tensorflow(size, kernel, stride, expected):
    # TF: out = ceil(in / stride), pad = max((out - 1) * stride + kernel - in, 0), extra after
    assert same_padding(size, kernel, stride) == expected


@pytest.mark.parametrize("size", [84, 85, 88])
def test_conv_same_equals_explicit_padding(size):
    torch.manual_seed(0)
    conv = Conv2dSame(3, 5, 4, stride=2)
    x = torch.randn(2, 3, size, size)
    top, bottom = same_padding(size, 4, 2)
    expected = F.conv2d(F.pad(x, (top, bottom, top, bottom)), conv.weight, conv.bias, 2)
    torch.testing.assert_close(conv(x), expected)
    assert conv(x).shape[-1] == math.ceil(size / 2)


def test_network_shapes_at_88_and_84():
    net88 = A3CNetwork(9, input_size=88)
    assert net88.trunk.fc1.in_features == 7744  # 11 * 11 * 64
    logits, value = net88(torch.zeros(3, 4, 88, 88, dtype=torch.uint8))
    assert logits.shape == (3, 9) and value.shape == (3, 1)
    net84 = A3CNetwork(6, input_size=84)
    assert net84.trunk.fc1.in_features == 7744  # 84 -> 21 -> 11 -> 11 under SAME
    assert net84(torch.zeros(2, 5, 4, 84, 84, dtype=torch.uint8))[0].shape == (2, 5, 6)


def test_layer_names_and_state_dict_keys():
    net = A3CNetwork(6)
    keys = set(net.state_dict())
    assert keys == {
        f"{prefix}{name}.{p}"
        for name in LAYER_NAMES
        for p in ("weight", "bias")
        for prefix in (["trunk."] if name.startswith(("conv", "fc1")) else [""])
    }
    assert net.layer("fc2") is net.fc2 and net.layer("conv3") is net.trunk.conv3
    with pytest.raises(KeyError, match="unknown layer 'fc4'"):
        net.layer("fc4")
    conv = [net.layer(n) for n in ("conv1", "conv2", "conv3")]
    assert [(c.out_channels, c.kernel_size, c.stride) for c in conv] == [
        (32, (8, 8), (4, 4)),
        (64, (4, 4), (2, 2)),
        (64, (3, 3), (1, 1)),
    ]


@pytest.mark.parametrize(("name", "gain"), [("conv1", 2.0), ("fc1", 2.0), ("fc2", 1.0)])
def test_orthogonal_init_with_the_papers_gains(name, gain):
    layer = A3CNetwork(6).layer(name)
    w = layer.weight.detach().flatten(1)
    rows = w @ w.T if w.shape[0] <= w.shape[1] else w.T @ w
    torch.testing.assert_close(rows, gain * torch.eye(rows.shape[0]), atol=1e-4, rtol=0)
    assert torch.count_nonzero(layer.bias) == 0


def test_uint8_input_is_scaled_inside_the_network():
    net = A3CNetwork(6)
    pixels = torch.randint(0, 256, (2, 4, 88, 88), dtype=torch.uint8)
    x = pixels.float() / 255.0
    for name in ("conv1", "conv2", "conv3"):
        x = torch.relu(net.layer(name)(x))
    hidden = torch.relu(net.trunk.fc1(x.flatten(1)))
    torch.testing.assert_close(net.trunk(pixels), hidden)


def test_actor_and_critic_share_the_trunk():
    modules = make_a3c_modules(6)
    td = TensorDict({"pixels": torch.zeros(2, 4, 88, 88, dtype=torch.uint8)}, [2])
    td = modules.critic(modules.actor(td))
    assert td["logits"].shape == (2, 6) and td["action"].dtype == torch.int64
    standalone = modules.value_operator(td.select("pixels"))["state_value"]
    torch.testing.assert_close(standalone, td["state_value"])
    actor_params = {id(p) for p in modules.actor.parameters()}
    assert {id(p) for p in modules.network.trunk.parameters()} <= actor_params
    value = modules.actor_critic.get_value_operator()(td.select("pixels"))["state_value"]
    torch.testing.assert_close(value, td["state_value"])
