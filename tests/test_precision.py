"""``precision=bf16``: the learners' forward under bf16 autocast, the heads and the losses in
fp32, close to fp32's losses and gradients; refused where the device has no bf16 units."""

from __future__ import annotations

import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict
from test_learner_conventions import sil_learner
from torch import nn

from torchrl_saev.models import make_a3c_modules
from torchrl_saev.models.decoder import make_decoder
from torchrl_saev.models.precision import FullPrecisionLinear, precision_autocast, precision_problem
from torchrl_saev.objectives import SAEVLoss, SILLoss, TBA3CLoss
from torchrl_saev.objectives.common import total_loss
from torchrl_saev.pretraining.config import DemoSource, PretrainJob, PretrainSettings
from torchrl_saev.pretraining.loop import Pretrainer, update_step
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.settings.checks import SettingsError, check_pretrain_settings, check_settings
from torchrl_saev.train import CONF_DIR
from torchrl_saev.training.a3c_learner import A3CLearner
from torchrl_saev.training.config import TrainerConfig
from torchrl_saev.training.shared_parameters import SharedParameters

AMD = {"cpu_name": "AMD EPYC", "avx512_bf16": False, "amx_bf16": False}
SAPPHIRE_RAPIDS = {"cpu_name": "Intel Xeon", "avx512_bf16": True, "amx_bf16": True}


def test_a_head_computes_in_fp32_inside_autocast_and_is_nn_linear_outside():
    torch.manual_seed(0)
    head = FullPrecisionLinear(512, 6)
    hidden = torch.randn(3, 512).to(torch.bfloat16)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        out = head(hidden)
        plain = nn.functional.linear(hidden, head.weight, head.bias)
    assert out.dtype == torch.float32 and plain.dtype == torch.bfloat16
    torch.testing.assert_close(out, hidden.float() @ head.weight.T + head.bias, rtol=0, atol=0)
    x = torch.randn(3, 512)
    assert torch.equal(head(x), nn.functional.linear(x, head.weight, head.bias))
    assert list(head.state_dict()) == ["weight", "bias"]


def segment(num_actions: int = 6, steps: int = 20) -> TensorDict:
    """One actor's t_max segment of the paper's 88x88 frames, with an episode end."""
    gen = torch.Generator().manual_seed(1)
    done = torch.zeros(steps, 1, dtype=torch.bool)
    done[7] = True
    frames = (steps, 4, 88, 88)
    return TensorDict(
        {
            "pixels": torch.randint(0, 256, frames, generator=gen, dtype=torch.uint8),
            "action": torch.randint(0, num_actions, (steps,), generator=gen),
            ("next", "pixels"): torch.randint(0, 256, frames, generator=gen, dtype=torch.uint8),
            ("next", "reward"): torch.randn(steps, 1, generator=gen) * 5,
            ("next", "done"): done,
            ("next", "terminated"): done.clone(),
        },
        [steps],
    )


def sil_batch(num_actions: int = 6, size: int = 64) -> TensorDict:
    gen = torch.Generator().manual_seed(2)
    return TensorDict(
        {
            "pixels": torch.randint(0, 256, (size, 4, 88, 88), generator=gen, dtype=torch.uint8),
            "action": torch.randint(0, num_actions, (size,), generator=gen),
            "return": torch.randn(size, 1, generator=gen) * 3,
        },
        [size],
    )


def losses_and_grads(loss_module, params, data, precision):
    """The loss terms and the gradients of their sum, the forward in ``precision``."""
    for p in params:
        p.grad = None
    with precision_autocast(precision, "cpu")():
        out = loss_module(data.clone())
    total_loss(out).backward()
    terms = {k: v.detach() for k, v in out.items() if k.startswith("loss_")}
    return terms, [p.grad.clone() for p in params]


def relative_errors(loss_module, params, data):
    terms32, grads32 = losses_and_grads(loss_module, params, data, "fp32")
    terms16, grads16 = losses_and_grads(loss_module, params, data, "bf16")
    loss_errors = {
        k: ((terms16[k] - v).abs() / v.abs().clamp_min(1e-3)).item() for k, v in terms32.items()
    }
    grad_errors = [
        ((g16 - g32).norm() / g32.norm()).item() for g16, g32 in zip(grads16, grads32, strict=True)
    ]
    return terms16, loss_errors, grad_errors


def paper_modules():
    torch.manual_seed(0)
    return make_a3c_modules(num_actions=6)


def test_bf16_a3c_losses_and_gradients_are_close_to_fp32_but_not_fp32():
    modules = paper_modules()
    loss = TBA3CLoss(modules.actor, modules.critic).make_value_estimator(
        gamma=0.99, value_transform=ReturnSpace().value_transform
    )
    params = list(modules.network.parameters())
    terms, loss_errors, grad_errors = relative_errors(loss, params, segment())
    assert all(v.dtype == torch.float32 for v in terms.values())
    assert max(loss_errors.values()) < 0.01, loss_errors
    assert max(grad_errors) < 0.1, grad_errors
    assert min(grad_errors) > 0  # bf16 products did run: every layer's gradient moved


def test_bf16_sil_losses_and_gradients_are_close_to_fp32():
    modules = paper_modules()
    loss = SILLoss(modules.actor, modules.critic)
    params = list(modules.network.parameters())
    _, loss_errors, grad_errors = relative_errors(loss, params, sil_batch())
    assert max(loss_errors.values()) < 0.01, loss_errors
    assert 0 < max(grad_errors) < 0.1, grad_errors


def test_bf16_pretraining_losses_and_gradients_are_close_to_fp32():
    modules = paper_modules()
    decoder = make_decoder(modules)
    loss = SAEVLoss(
        modules.actor,
        modules.critic,
        decoder,
        supervised_coeff=1.0,
        value_coeff=1.0,
        reconstruction_coeff=1.0,
    )
    params = list(modules.network.parameters()) + list(decoder.parameters())
    data = sil_batch(size=32)
    terms, loss_errors, grad_errors = relative_errors(loss, params, data)
    assert {"loss_supervised", "loss_value", "loss_reconstruction"} <= set(terms.keys())
    assert max(loss_errors.values()) < 0.01, loss_errors
    assert 0 < max(grad_errors) < 0.1, grad_errors


class AutocastSpy(nn.Module):
    """A loss term that records whether its forward ran under CPU autocast."""

    def __init__(self, weight: nn.Parameter):
        super().__init__()
        self.weight = weight
        self.seen: list[bool] = []

    def forward(self, td):
        self.seen.append(torch.is_autocast_enabled("cpu"))
        return TensorDict({"loss_spy": self.weight.sum()}, batch_size=[])


@pytest.mark.parametrize("precision", ["fp32", "bf16"])
def test_each_learner_runs_its_forward_in_its_precision_and_steps_in_fp32(precision):
    weight = nn.Parameter(torch.zeros(2))
    shared = SharedParameters([weight], torch.optim.SGD([weight], lr=0.1), None)
    a3c = AutocastSpy(weight)
    A3CLearner(a3c, shared, precision=precision).update(TensorDict({}, batch_size=[20]))

    learner, sil_weight = sil_learner("interleaved", loss=AutocastSpy, precision=precision)
    learner.begin()
    learner.after_a3c_update(samples=20, updates=1)
    learner.end()
    sil = learner.loss_module

    pre_weight = nn.Parameter(torch.zeros(2))
    pre = AutocastSpy(pre_weight)
    optimizer = torch.optim.SGD([pre_weight], lr=0.1)
    update_step(
        Pretrainer(None, None, pre, optimizer, precision_autocast(precision, "cpu")),
        TensorDict({}, batch_size=[32]),
    )
    assert a3c.seen == sil.seen == pre.seen == [precision == "bf16"]
    # the steps themselves: one SGD step of each learner on its fp32 weight
    for stepped in (weight, sil_weight, pre_weight):
        assert stepped.dtype == torch.float32
        assert stepped.tolist() == pytest.approx([-0.1, -0.1])


def test_an_unknown_precision_is_refused_by_each_entry():
    with pytest.raises(ValueError, match=r"precision='fp16'; expected one of \('fp32', 'bf16'\)"):
        precision_autocast("fp16", "cpu")
    assert TrainerConfig(run_dir=".", precision="fp16").problems() == [
        "precision=fp16: expected fp32 or bf16"
    ]


def test_bf16_is_refused_in_one_line_where_the_cpu_has_no_bf16_units(monkeypatch):
    monkeypatch.setattr(torch.cpu, "get_capabilities", lambda: AMD)
    assert precision_problem("precision", "bf16", "cpu") == (
        "precision=bf16: AMD EPYC has no bf16 units (avx512_bf16 or amx_bf16), "
        "so bf16 would run slower than fp32; use precision=fp32"
    )
    assert precision_problem("precision", "fp32", "cpu") is None
    assert precision_problem("precision", "bf16", "mps") == (
        "precision=bf16: on mps only fp32 is supported; use precision=fp32"
    )
    monkeypatch.setattr(torch.cpu, "get_capabilities", lambda: SAPPHIRE_RAPIDS)
    assert precision_problem("precision", "bf16", "cpu") is None


def test_bf16_is_refused_on_a_gpu_without_native_bf16(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "get_device_name", lambda *a: "Tesla T4")
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation: False)
    assert precision_problem("precision", "bf16", "cuda:0") == (
        "precision=bf16: Tesla T4 has no native bf16; use precision=fp32"
    )
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation: True)
    assert precision_problem("precision", "bf16", "cuda") is None


def config(tmp_path, *overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        return compose(
            "config", overrides=[f"run_dir={tmp_path / 'run'}", "+exp=smoke", *overrides]
        )


def test_both_commands_check_the_precision_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setattr(torch.cpu, "get_capabilities", lambda: AMD)
    assert config(tmp_path).precision == "fp32"
    for check in (check_settings, check_pretrain_settings):
        overrides = ("pretrain=sl_v",) if check is check_pretrain_settings else ()
        with pytest.raises(SettingsError) as info:
            check(config(tmp_path, "precision=bf16", *overrides))
        assert [p for p in info.value.problems if p.startswith("precision")] == [
            precision_problem("precision", "bf16", "cpu")
        ]
        with pytest.raises(SettingsError) as info:
            check(config(tmp_path, "precision=fp16", *overrides))
        assert "precision=fp16: expected fp32 or bf16" in info.value.problems
    monkeypatch.setattr(torch.cpu, "get_capabilities", lambda: SAPPHIRE_RAPIDS)
    assert check_settings(config(tmp_path, "precision=bf16")).precision == "bf16"


def test_a_bf16_pre_training_has_its_own_cache_key_and_fp32_keeps_its_own():
    def job(**kwargs):
        return PretrainJob(DemoSource("MsPacman", (1, 2)), PretrainSettings(name="sl_v"), **kwargs)

    assert "precision" not in job().key()
    assert job(precision="fp32").key() == job().key()
    assert job(precision="bf16").key() == {**job().key(), "precision": "bf16"}
