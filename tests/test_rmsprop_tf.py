"""RMSpropTF against a NumPy transcription of TensorFlow 1's RMSProp, and its wiring."""

from __future__ import annotations

import copy
import doctest
import io

import numpy as np
import pytest
import torch
from cartpole import cartpole_parts
from hydra import compose, initialize_config_dir

import torchrl_saev
from torchrl_saev.artefacts.checkpoint import load_checkpoint, save_checkpoint
from torchrl_saev.optim import RMSpropTF, rmsprop_tf
from torchrl_saev.settings.typed import typed_settings
from torchrl_saev.train import CONF_DIR, trainer_config
from torchrl_saev.training.config import OptimConfig
from torchrl_saev.training.shared_parameters import SharedParameters
from torchrl_saev.training.trainer import Trainer

SHAPES = [(3, 4), (5,)]
LR = 7e-4


def tf_rmsprop_reference(grads, lrs, alpha, eps, momentum, floors=None):
    """tf.train.RMSPropOptimizer (centered=False) in float64, from zero parameters:
    ms starts at 1, eps inside the square root, momentum accumulates lr-scaled steps;
    ``floors`` (one per step, None: none): the denominator's mean square is
    max(ms, floor), beyond TensorFlow."""
    thetas = [np.zeros(shape) for shape in SHAPES]
    ms = [np.ones(shape) for shape in SHAPES]
    mom = [np.zeros(shape) for shape in SHAPES]
    floors = floors or [None] * len(grads)
    for step_grads, lr, floor in zip(grads, lrs, floors, strict=True):
        for i, g in enumerate(step_grads):
            ms[i] = alpha * ms[i] + (1.0 - alpha) * g * g
            seen = ms[i] if floor is None else np.maximum(ms[i], floor)
            update = lr * g / np.sqrt(seen + eps)
            if momentum > 0:
                mom[i] = momentum * mom[i] + update
                thetas[i] = thetas[i] - mom[i]
            else:
                thetas[i] = thetas[i] - update
    return thetas


def random_grads(steps: int, scale: float, seed: int = 0) -> list[list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [[scale * rng.standard_normal(shape) for shape in SHAPES] for _ in range(steps)]


def zero_params() -> list[torch.nn.Parameter]:
    # from zero the parameters are the sum of the steps, so float32 resolves even
    # the steps of 1e-6 gradients
    return [torch.nn.Parameter(torch.zeros(shape)) for shape in SHAPES]


def run_steps(optimizer, params, grads, lrs=None, step=None, floors=None) -> None:
    for i, step_grads in enumerate(grads):
        if lrs is not None:
            optimizer.param_groups[0]["lr"].fill_(lrs[i])
        if floors is not None:
            optimizer.param_groups[0]["square_avg_floor"].fill_(floors[i])
        for p, g in zip(params, step_grads, strict=True):
            p.grad = torch.as_tensor(g, dtype=torch.float32)
        (step or optimizer.step)()


def assert_matches(params, expected) -> None:
    for p, e in zip(params, expected, strict=True):
        np.testing.assert_allclose(
            p.detach().double().numpy(), e, rtol=1e-5, atol=1e-6 * np.abs(e).max()
        )


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 1.0])
@pytest.mark.parametrize("momentum", [0.0, 0.9])
@pytest.mark.parametrize("eps", [1e-5, 1e-4])
def test_matches_tensorflow_formula(scale, momentum, eps):
    grads = random_grads(5, scale)
    params = zero_params()
    optimizer = RMSpropTF(params, lr=LR, alpha=0.99, eps=eps, momentum=momentum)
    run_steps(optimizer, params, grads)
    assert_matches(params, tf_rmsprop_reference(grads, [LR] * 5, 0.99, eps, momentum))
    state = optimizer.state[params[0]]
    assert float(state["step"]) == 5
    assert ("momentum_buffer" in state) == (momentum > 0)


def test_first_step_is_far_smaller_than_torchs():
    g = 1e-3
    tf_param, torch_param = torch.nn.Parameter(torch.zeros(1)), torch.nn.Parameter(torch.zeros(1))
    tf_opt = RMSpropTF([tf_param], lr=LR, alpha=0.99, eps=1e-5)
    torch_opt = torch.optim.RMSprop([torch_param], lr=LR, alpha=0.99, eps=1e-5)
    for param, optimizer in [(tf_param, tf_opt), (torch_param, torch_opt)]:
        param.grad = torch.full((1,), g)
        optimizer.step()
    tf_step, torch_step = -tf_param.item(), -torch_param.item()
    assert tf_step == pytest.approx(LR * g / np.sqrt(0.01 * g**2 + 0.99 + 1e-5), rel=1e-5)
    assert tf_step < LR / 100
    assert torch_step == pytest.approx(LR * g / (0.1 * g + 1e-5), rel=1e-4)
    assert torch_step > 9 * LR


@pytest.mark.parametrize("momentum", [0.0, 0.9])
def test_tensor_lr_annealed_in_place(momentum):
    grads = random_grads(5, 1e-3, seed=1)
    lrs = [LR * (1 - i / 5) for i in range(5)]
    params = zero_params()
    optimizer = RMSpropTF(params, lr=torch.tensor(LR), momentum=momentum)
    run_steps(optimizer, params, grads, lrs)
    # with momentum TensorFlow scales each step by its own lr before accumulating
    assert_matches(params, tf_rmsprop_reference(grads, lrs, 0.99, 1e-5, momentum))


@pytest.mark.parametrize("momentum", [0.0, 0.9])
def test_compiled_step_matches_eager(compile_available, momentum):
    grads = random_grads(5, 1e-3, seed=2)
    lrs = [LR * (1 - i / 5) for i in range(5)]
    eager_params, compiled_params = zero_params(), zero_params()
    eager = RMSpropTF(eager_params, lr=torch.tensor(LR), momentum=momentum)
    compiled = RMSpropTF(compiled_params, lr=torch.tensor(LR), momentum=momentum)
    run_steps(eager, eager_params, grads, lrs)
    # one graph (a graph break would hand the update back to eager unnoticed), which
    # annealing the tensor lr must not recompile; the reset forgets the steps
    # compiled for other optimizers, whose guards would fail here too
    torch._dynamo.reset()
    step = torch.compile(compiled.step, fullgraph=True)
    with torch._dynamo.config.patch(error_on_recompile=True):
        run_steps(compiled, compiled_params, grads, lrs, step=step)
    for p, q in zip(compiled_params, eager_params, strict=True):
        torch.testing.assert_close(p, q)
    for key in compiled.state[compiled_params[0]]:
        torch.testing.assert_close(
            compiled.state[compiled_params[0]][key], eager.state[eager_params[0]][key]
        )


FLOORS = [1.0, 0.3, 1e-2, 1e-4, 1e-5]  # eps ** (t / N) as the head-start schedule lowers it


@pytest.mark.parametrize("momentum", [0.0, 0.9])
def test_a_floor_under_the_mean_square_bounds_the_step(momentum):
    # a fast decay (alpha 0.1): the mean square falls below the floors within the 5 steps
    grads = random_grads(5, 1e-3, seed=3)
    params = zero_params()
    optimizer = RMSpropTF(
        params, lr=LR, alpha=0.1, momentum=momentum, square_avg_floor=torch.tensor(1.0)
    )
    floors = [1.0, 0.5, 0.3, 0.2, 0.1]  # above the decayed mean square at every step
    run_steps(optimizer, params, grads, floors=floors)
    expected = tf_rmsprop_reference(grads, [LR] * 5, 0.1, 1e-5, momentum, floors)
    assert_matches(params, expected)
    unfloored = tf_rmsprop_reference(grads, [LR] * 5, 0.1, 1e-5, momentum)
    assert np.abs(expected[0]).max() < 0.1 * np.abs(unfloored[0]).max()  # it bounds it
    # the mean square itself is TensorFlow's, as without a floor
    ms = np.ones(SHAPES[0])
    for step_grads in grads:
        ms = 0.1 * ms + 0.9 * step_grads[0] ** 2
    np.testing.assert_allclose(optimizer.state[params[0]]["square_avg"].numpy(), ms, rtol=1e-5)


def test_the_floor_lowered_in_place_is_not_recompiled(compile_available):
    grads = random_grads(5, 1e-3, seed=4)
    eager_params, compiled_params = zero_params(), zero_params()
    eager = RMSpropTF(eager_params, lr=torch.tensor(LR), square_avg_floor=torch.tensor(1.0))
    compiled = RMSpropTF(compiled_params, lr=torch.tensor(LR), square_avg_floor=torch.tensor(1.0))
    run_steps(eager, eager_params, grads, floors=FLOORS)
    torch._dynamo.reset()
    step = torch.compile(compiled.step, fullgraph=True)
    with torch._dynamo.config.patch(error_on_recompile=True):
        run_steps(compiled, compiled_params, grads, step=step, floors=FLOORS)
    for p, q in zip(compiled_params, eager_params, strict=True):
        torch.testing.assert_close(p, q)


def test_a_state_from_before_the_floor_loads_without_one():
    params = zero_params()
    optimizer = RMSpropTF(params, lr=LR)
    state = optimizer.state_dict()
    for group in state["param_groups"]:
        del group["square_avg_floor"]  # as saved before the option existed
    fresh = RMSpropTF(zero_params(), lr=LR, square_avg_floor=0.5)
    fresh.load_state_dict(state)
    assert fresh.param_groups[0]["square_avg_floor"] is None


@pytest.mark.parametrize("momentum", [0.0, 0.9])
def test_state_dict_round_trip(momentum):
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(4, 3), torch.nn.Linear(3, 2))
    optimizer = RMSpropTF(model.parameters(), lr=torch.tensor(LR), momentum=momentum)
    head = {id(p) for p in model[1].parameters()}

    def train(model, optimizer, steps, seed, frozen=()):
        generator = torch.Generator().manual_seed(seed)
        for _ in range(steps):
            for p in model.parameters():
                p.grad = None if id(p) in frozen else torch.randn(p.shape, generator=generator)
            optimizer.step()

    # the head gets no gradient before the save, so its state is created after the load
    train(model, optimizer, 3, seed=1, frozen=head)
    buffer = io.BytesIO()
    torch.save(optimizer.state_dict(), buffer)
    buffer.seek(0)
    clone = copy.deepcopy(model)
    restored = RMSpropTF(clone.parameters(), lr=torch.tensor(1.0), momentum=momentum)
    restored.load_state_dict(torch.load(buffer, weights_only=True))
    assert float(restored.param_groups[0]["lr"]) == pytest.approx(LR)
    assert all(p not in restored.state for p in clone[1].parameters())
    train(model, optimizer, 2, seed=2)
    train(clone, restored, 2, seed=2)
    for p, q in zip(model.parameters(), clone.parameters(), strict=True):
        assert torch.equal(p, q)
    for p, q in zip(model.parameters(), clone.parameters(), strict=True):
        for key, value in optimizer.state[p].items():
            assert torch.equal(value, restored.state[q][key])


def test_docstring_example_runs():
    result = doctest.testmod(rmsprop_tf)
    assert result.attempted > 0 and result.failed == 0


def test_exported_from_the_package():
    assert torchrl_saev.RMSpropTF is RMSpropTF


def optim_cfg(**overrides):
    cfg = {
        "kind": "tf",
        "lr": LR,
        "alpha": 0.99,
        "eps": 1e-5,
        "momentum": 0.0,
        "max_grad_norm": 0.5,
        "compile_step": False,
    }
    return OptimConfig(**{**cfg, **overrides})


def test_config_picks_the_optimizer():
    model = torch.nn.Linear(3, 2)
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        default = typed_settings(compose("config", overrides=["run_dir=r"])).optim
    assert default.kind == "tf"
    net = SharedParameters.from_config(model.parameters(), default)
    assert type(net.optimizer) is RMSpropTF and net.optimizer_kind == "tf"
    # a compiled step anneals a tensor lr, whichever the kind
    assert isinstance(net.optimizer.param_groups[0]["lr"], torch.Tensor)

    net = SharedParameters.from_config(model.parameters(), optim_cfg(kind="torch"))
    assert type(net.optimizer) is torch.optim.RMSprop and net.optimizer_kind == "torch"
    assert net.optimizer.param_groups[0]["eps"] == 1e-5

    with pytest.raises(ValueError, match=r"optim.kind='adam' is not one of \['tf', 'torch'\]"):
        SharedParameters.from_config(model.parameters(), optim_cfg(kind="adam"))


def cartpole_trainer(run_dir, kind: str) -> Trainer:
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose(
            "config",
            overrides=[f"run_dir={run_dir}", "algo=a3c", f"optim.kind={kind}"],
        )
    return Trainer(trainer_config(cfg), cartpole_parts())


def test_resume_refuses_the_other_kind(tmp_path):
    saved = tmp_path / "saved"
    cartpole_trainer(saved, "torch").save()
    assert load_checkpoint(saved / "checkpoints" / "last.pt")["optimizer_kind"] == "torch"
    with pytest.raises(ValueError) as err:
        cartpole_trainer(tmp_path / "new", "tf").resume(saved)
    message = str(err.value)
    assert "optim.kind=torch" in message and "optim.kind=tf" in message
    assert str(saved / "checkpoints" / "last.pt") in message
    cartpole_trainer(tmp_path / "new", "torch").resume(saved)


def test_checkpoint_without_a_kind_was_torch(tmp_path):
    saved = tmp_path / "saved"
    cartpole_trainer(saved, "torch").save()
    path = saved / "checkpoints" / "last.pt"
    state = load_checkpoint(path)
    del state["optimizer_kind"]
    save_checkpoint(state, path)
    with pytest.raises(ValueError, match="optim.kind=torch; this run has optim.kind=tf"):
        cartpole_trainer(tmp_path / "new", "tf").resume(saved)
    cartpole_trainer(tmp_path / "new", "torch").resume(saved)
