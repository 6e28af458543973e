"""SAEVLoss values against hand computation, gradients per variant, and the decoder."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from torchrl_saev.models import make_a3c_modules
from torchrl_saev.models.decoder import A3CDecoder, ConvTranspose2dSame, make_decoder
from torchrl_saev.models.same_padding import Conv2dSame
from torchrl_saev.objectives.saev import SAEVLoss

# input 8: conv1 -> 2, conv2/conv3 -> 1, so fc1 reads 64 features
SIZE = 8
VARIANTS = {
    "sl": dict(value_coeff=None, reconstruction_coeff=None),
    "sl_v": dict(reconstruction_coeff=None),
    "sl_v_ae": dict(),
    "ae": dict(supervised_coeff=None, value_coeff=None),
}
TRUNK_WEIGHTS = [
    "trunk.conv1.weight",
    "trunk.conv2.weight",
    "trunk.conv3.weight",
    "trunk.fc1.weight",
]


def tiny(seed: int = 0):
    torch.manual_seed(seed)
    modules = make_a3c_modules(num_actions=3, input_size=SIZE)
    return modules, make_decoder(modules)


def fixed_heads(modules, decoder):
    """Heads that ignore the features: logits (0, 0, ln 2), value 1, reconstruction 0.5."""
    net = modules.network
    with torch.no_grad():
        net.fc2.weight.zero_()
        net.fc2.bias.copy_(torch.tensor([0.0, 0.0, math.log(2.0)]))
        net.fc3.weight.zero_()
        net.fc3.bias.fill_(1.0)
        decoder.module.deconv3.weight.zero_()
        decoder.module.deconv3.bias.fill_(0.5)


def batch() -> TensorDict:
    pixels = torch.stack([torch.full((4, SIZE, SIZE), v, dtype=torch.uint8) for v in (0, 255, 51)])
    return TensorDict(
        {
            "pixels": pixels,
            "action": torch.tensor([0, 2, 1]),
            "return": torch.tensor([[2.0], [0.5], [3.0]]),
        },
        [3],
    )


def make_loss(modules, decoder, variant: str, **kwargs) -> SAEVLoss:
    return SAEVLoss(modules.actor, modules.critic, decoder, **VARIANTS[variant], **kwargs)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_values_against_hand_computation(variant):
    modules, decoder = tiny()
    fixed_heads(modules, decoder)
    out = make_loss(modules, decoder, variant, l2_coeff=0.0)(batch())
    ln2 = math.log(2.0)
    # pi = (1/4, 1/4, 1/2): CE of actions (0, 2, 1) = (2 ln2, ln2, 2 ln2); G - V = (1, -0.5, 2)
    expected = {
        "sl": {"loss_supervised": 5 * ln2 / 3, "accuracy": 1 / 3},
        "sl_v": {
            "loss_supervised": (2 * ln2 * 1 + 0 + 2 * ln2 * 2) / 3,
            "loss_value": 0.5 * (1 + 0.25 + 4) / 3,
            "accuracy": 1 / 3,
        },
        "ae": {},
    }
    expected["sl_v_ae"] = dict(expected["sl_v"])
    # reconstruction 0.5 everywhere vs targets 0, 1, 0.2: the same error at every pixel
    recon = (0.5 * 0.25 + 0.5 * 0.25 + 0.5 * 0.09) / 3
    for name in ("sl_v_ae", "ae"):
        expected[name]["loss_reconstruction"] = recon
    expected = {**expected[variant], "loss_l2": 0.0}
    assert sorted(out.keys()) == sorted(expected)
    for key, value in expected.items():
        assert out[key].item() == pytest.approx(value, rel=1e-5), key


def test_weights_scale_terms():
    modules, decoder = tiny()
    fixed_heads(modules, decoder)
    out = make_loss(
        modules,
        decoder,
        "sl_v_ae",
        l2_coeff=0.0,
        supervised_coeff=2.0,
        value_coeff=0.005,
        reconstruction_coeff=0.1,
    )(batch())
    assert out["loss_supervised"].item() == pytest.approx(2.0 * 2 * math.log(2.0), rel=1e-5)
    assert out["loss_value"].item() == pytest.approx(0.005 * 0.875, rel=1e-5)
    assert out["loss_reconstruction"].item() == pytest.approx(0.1 * 0.295 / 3, rel=1e-5)


# per sample, with the fixed heads: CE (2 ln2, ln2, 2 ln2), G - V (1, -0.5, 2), reconstruction
# 0.5 * squared error (0.125, 0.125, 0.045)
LN2 = math.log(2.0)
PER_SAMPLE = {
    "loss_supervised": [2 * LN2 * 1, 0.0, 2 * LN2 * 2],
    "loss_value": [0.5, 0.125, 2.0],
    "loss_reconstruction": [0.125, 0.125, 0.045],
}


@pytest.mark.parametrize("reduction", ["mean", "sum", "none"])
def test_reduction_over_the_batch(reduction):
    modules, decoder = tiny()
    fixed_heads(modules, decoder)
    loss = make_loss(modules, decoder, "sl_v_ae", l2_coeff=1.0, reduction=reduction)
    out = loss(batch())
    reduce = {"mean": np.mean, "sum": np.sum, "none": np.asarray}[reduction]
    for key, values in PER_SAMPLE.items():
        expected = reduce(values)
        assert out[key].shape == np.shape(expected), key
        np.testing.assert_allclose(out[key].detach().numpy(), expected, rtol=1e-5, err_msg=key)
    # the weights' L2 and the accuracy do not depend on the reduction over samples
    mean = make_loss(modules, decoder, "sl_v_ae", l2_coeff=1.0)(batch())
    assert out["loss_l2"] == mean["loss_l2"] and out["loss_l2"].shape == ()
    assert out["accuracy"].item() == pytest.approx(1 / 3)


@pytest.mark.parametrize(
    "variant,in_keys,out_keys",
    [
        ("sl", ["pixels", "action"], ["loss_supervised", "accuracy", "loss_l2"]),
        (
            "sl_v",
            ["pixels", "action", "return"],
            ["loss_supervised", "accuracy", "loss_value", "loss_l2"],
        ),
        ("ae", ["pixels"], ["loss_reconstruction", "loss_l2"]),
    ],
)
def test_a_none_coefficient_turns_its_term_off(variant, in_keys, out_keys):
    modules, decoder = tiny()
    loss = make_loss(modules, decoder, variant)
    assert loss.in_keys == in_keys
    assert loss.out_keys == out_keys
    # the entries outside in_keys are not read: the loss runs without them
    td = batch().select(*in_keys)
    assert sorted(loss(td).keys()) == sorted(out_keys)
    no_l2 = make_loss(modules, decoder, variant, l2_coeff=None)
    assert "loss_l2" not in no_l2.out_keys and "loss_l2" not in no_l2(td).keys()


def test_a_value_term_with_coefficient_zero_still_weights_the_supervised_term():
    modules, decoder = tiny()
    fixed_heads(modules, decoder)
    off = make_loss(modules, decoder, "sl", l2_coeff=None)(batch())
    zero = make_loss(modules, decoder, "sl_v", value_coeff=0.0, l2_coeff=None)(batch())
    assert zero["loss_value"].item() == 0.0
    assert off["loss_supervised"].item() == pytest.approx(np.mean([2 * LN2, LN2, 2 * LN2]))
    assert zero["loss_supervised"].item() == pytest.approx(np.mean(PER_SAMPLE["loss_supervised"]))


def test_the_authors_value_loss_penalises_only_overestimates():
    """``value_loss="overestimate"``: ``0.5 max(V - G, 0)^2`` (the authors' pre-training
    code), written out in NumPy; the supervised term's ``(G - V)_+`` weight is unchanged."""
    torch.manual_seed(1)
    modules, decoder = tiny()
    td = batch()
    td["return"] = torch.tensor([[2.0], [-1.0], [3.0]])  # a fresh value head is near 0
    paper = make_loss(modules, decoder, "sl_v", l2_coeff=None, reduction="none")(td)
    code = make_loss(
        modules, decoder, "sl_v", l2_coeff=None, value_coeff=0.01, value_loss="overestimate"
    )
    out = code(td)
    with torch.no_grad():
        value = modules.critic(modules.actor(td.copy()))["state_value"].squeeze(-1).numpy()
    returns = td["return"].squeeze(-1).numpy()
    expected = 0.01 * np.mean(0.5 * np.maximum(value - returns, 0.0) ** 2)
    assert out["loss_value"].item() == pytest.approx(expected, rel=1e-5)
    assert (value > returns).any() and (value < returns).any()  # both sides are exercised
    assert out["loss_supervised"].item() == pytest.approx(
        paper["loss_supervised"].mean().item(), rel=1e-6
    )
    # with the fixed heads (V = 1, G - V = (1, -0.5, 2)) only the second sample counts
    fixed_heads(modules, decoder)
    fixed = make_loss(modules, decoder, "sl_v", l2_coeff=None, value_loss="overestimate")(batch())
    assert fixed["loss_value"].item() == pytest.approx(0.5 * 0.25 / 3, rel=1e-5)
    with pytest.raises(ValueError, match="value_loss='under'.*squared"):
        make_loss(modules, decoder, "sl_v", value_loss="under")


def test_coefficients_are_schedulable_buffers():
    modules, decoder = tiny()
    fixed_heads(modules, decoder)
    loss = make_loss(modules, decoder, "sl_v", l2_coeff=0.0)
    assert {"supervised_coeff", "value_coeff", "l2_coeff"} <= set(dict(loss.named_buffers()))
    assert loss.reconstruction_coeff is None
    loss.value_coeff = 0.5  # in place, as TorchRL's schedulable coefficients
    assert isinstance(loss.value_coeff, torch.Tensor)
    assert loss(batch())["loss_value"].item() == pytest.approx(0.5 * 0.875, rel=1e-5)


def full_size_batch():
    """A fresh 88x88 network and decoder, random frames, and the decoder's output on them."""
    torch.manual_seed(0)
    modules = make_a3c_modules(num_actions=3)
    decoder = make_decoder(modules)
    td = TensorDict({"pixels": torch.randint(0, 256, (3, 4, 88, 88), dtype=torch.uint8)}, [3])
    with torch.no_grad():
        recon = decoder(modules.actor(td.copy()))["reconstruction"].double().numpy()
    return modules, decoder, td, recon


@pytest.mark.parametrize("reduction", ["mean", "sum"])
def test_reconstruction_against_numpy(reduction):
    modules, decoder, td, recon = full_size_batch()
    target = td["pixels"].numpy().astype(np.float64) / 255.0
    squared = (recon - target) ** 2
    per_sample = squared.mean(axis=(1, 2, 3)) if reduction == "mean" else squared.sum((1, 2, 3))
    expected = (0.5 * per_sample).mean()
    loss = make_loss(modules, decoder, "ae", l2_coeff=0.0, reconstruction_reduction=reduction)
    assert loss(td)["loss_reconstruction"].item() == pytest.approx(expected, rel=1e-5)


def test_sum_is_the_mean_times_the_inputs_per_sample():
    modules, decoder, td, _ = full_size_batch()
    terms = {
        reduction: make_loss(modules, decoder, "ae", reconstruction_reduction=reduction)(td)
        for reduction in ("mean", "sum")
    }
    ratio = terms["sum"]["loss_reconstruction"] / terms["mean"]["loss_reconstruction"]
    assert ratio.item() == pytest.approx(4 * 88 * 88, rel=1e-6)
    assert terms["sum"]["loss_l2"] == terms["mean"]["loss_l2"]


@pytest.mark.parametrize(
    "variant,heads",
    [
        ("sl", ["fc2.weight"]),
        ("sl_v", ["fc2.weight", "fc3.weight"]),
        ("sl_v_ae", ["fc2.weight", "fc3.weight"]),
        ("ae", []),
    ],
)
def test_l2_is_half_sum_of_squares_of_trained_weights(variant, heads):
    modules, decoder = tiny()
    params = dict(modules.network.named_parameters())
    expected = 1e-5 * 0.5 * sum(params[n].pow(2).sum().item() for n in TRUNK_WEIGHTS + heads)
    out = make_loss(modules, decoder, variant)(batch())
    assert out["loss_l2"].item() == pytest.approx(expected, rel=1e-5)
    assert expected > 0


def test_l2_modules_override():
    modules, decoder = tiny()
    loss = make_loss(modules, decoder, "sl", l2_coeff=2.0, l2_modules=[modules.network.fc2])
    expected = 2.0 * 0.5 * modules.network.fc2.weight.pow(2).sum().item()
    assert loss(batch())["loss_l2"].item() == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize(
    "variant,untouched",
    [("sl", {"fc3", "decoder"}), ("sl_v", {"decoder"}), ("sl_v_ae", set()), ("ae", {"fc2", "fc3"})],
)
def test_gradients_reach_exactly_the_trained_layers(variant, untouched):
    modules, decoder = tiny()
    td = batch()
    td["pixels"] = torch.randint(0, 256, td["pixels"].shape, dtype=torch.uint8)
    out = make_loss(modules, decoder, variant)(td)
    sum(v for k, v in out.items() if k.startswith("loss_")).backward()
    layers = {
        "conv1": modules.network.trunk.conv1,
        "conv2": modules.network.trunk.conv2,
        "conv3": modules.network.trunk.conv3,
        "fc1": modules.network.trunk.fc1,
        "fc2": modules.network.fc2,
        "fc3": modules.network.fc3,
        "decoder": decoder,
    }
    for name, layer in layers.items():
        grads = [p.grad for p in layer.parameters()]
        if name in untouched:
            assert all(g is None for g in grads), name
        else:
            assert all(g is not None for g in grads), name
            assert sum(g.abs().sum().item() for g in grads) > 0, name


def test_human_action_in_input_is_kept():
    modules, decoder = tiny()
    td = batch()
    make_loss(modules, decoder, "sl_v_ae")(td)
    assert td["action"].tolist() == [0, 2, 1]
    assert "logits" not in td.keys()


def test_return_without_trailing_dim_and_missing_return():
    modules, decoder = tiny()
    fixed_heads(modules, decoder)
    td = batch()
    td["return"] = td["return"].squeeze(-1)
    loss = make_loss(modules, decoder, "sl_v", l2_coeff=0.0)
    assert loss(td)["loss_value"].item() == pytest.approx(0.875, rel=1e-5)
    del td["return"]
    with pytest.raises(KeyError, match="SAEVLoss: the value term needs .* under 'return'"):
        loss(td)


def test_set_keys_and_in_keys():
    modules, decoder = tiny()
    fixed_heads(modules, decoder)
    loss = make_loss(modules, decoder, "sl_v_ae", l2_coeff=0.0)
    loss.set_keys(action="human_action", returns="G")
    assert loss.in_keys == ["pixels", "human_action", "G"]
    td = batch().rename_key_("action", "human_action").rename_key_("return", "G")
    out = loss(td)
    assert out["accuracy"].item() == pytest.approx(1 / 3)
    assert out["loss_value"].item() == pytest.approx(0.875, rel=1e-5)


def test_bad_arguments():
    modules, decoder = tiny()
    with pytest.raises(ValueError, match="at least one term"):
        SAEVLoss(
            modules.actor,
            modules.critic,
            decoder,
            supervised_coeff=None,
            value_coeff=None,
            reconstruction_coeff=None,
        )
    with pytest.raises(ValueError, match=r"reconstruction term \(reconstruction_coeff not None"):
        SAEVLoss(modules.actor, modules.critic, None)
    with pytest.raises(ValueError, match=r"value term \(value_coeff not None\) needs a critic"):
        SAEVLoss(modules.actor, None, decoder)
    with pytest.raises(
        ValueError, match=r"reduction='batch', expected one of \('mean', 'sum', 'none'\)"
    ):
        SAEVLoss(modules.actor, modules.critic, decoder, reduction="batch")
    with pytest.raises(ValueError, match="value_coeff must be a float"):
        SAEVLoss(modules.actor, modules.critic, decoder, value_coeff=True)
    with pytest.raises(
        ValueError, match=r"reconstruction_reduction='none', expected one of \('mean', 'sum'\)"
    ):
        SAEVLoss(modules.actor, modules.critic, decoder, reconstruction_reduction="none")


@pytest.mark.parametrize(
    "size,kernel,stride", [(88, 8, 4), (22, 4, 2), (11, 3, 1), (84, 8, 4), (21, 4, 2), (10, 2, 4)]
)
def test_transposed_conv_is_the_adjoint_of_the_same_conv(size, kernel, stride):
    """TF's SAME conv2d_transpose is the gradient of the SAME conv: <Cx, y> = <x, C^T y>."""
    torch.manual_seed(0)
    conv = Conv2dSame(3, 5, kernel, stride=stride, bias=False)
    deconv = ConvTranspose2dSame(5, 3, kernel, stride, output_size=size)
    deconv.bias = None
    deconv.weight.data.copy_(conv.weight.data)
    x = torch.randn(2, 3, size, size, dtype=torch.float64)
    conv, deconv = conv.double(), deconv.double()
    y = torch.randn_like(conv(x))
    assert (conv(x) * y).sum().item() == pytest.approx((deconv(y) * x).sum().item(), rel=1e-9)


@pytest.mark.parametrize("size", [88, 84])
def test_decoder_output_matches_input(size):
    decoder = A3CDecoder(input_size=size)
    assert decoder(torch.zeros(1, 2, 512)).shape == (1, 2, 4, size, size)
    assert decoder.fc.out_features == 64 * 11 * 11


def test_transposed_conv_rejects_impossible_size():
    with pytest.raises(ValueError, match="cannot map"):
        ConvTranspose2dSame(2, 2, 4, 2, output_size=22)(torch.zeros(1, 2, 10, 10))
