"""The clipping and the optimizer step of the shared parameters: TensorFlow's
``clip_by_global_norm`` and RMSProp written out in NumPy, and the compiled step in the
shared parameters against the eager one."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from torchrl_saev.training.config import OptimConfig
from torchrl_saev.training.optim import CompiledStep, clip_by_global_norm_, set_lr
from torchrl_saev.training.shared_parameters import SharedParameters

SHAPES = [(6, 5), (5,), (2, 3, 3)]
CLIP = 0.5


def numpy_clip_by_global_norm(grads, clip_norm):
    """tf.clip_by_global_norm: t * clip_norm / max(global_norm, clip_norm)."""
    norm = np.sqrt(sum((g.astype(np.float64) ** 2).sum() for g in grads))
    return [g * clip_norm / max(norm, clip_norm) for g in grads], norm


def random_grads(scale: float, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [(scale * rng.standard_normal(shape)).astype(np.float32) for shape in SHAPES]


@pytest.mark.parametrize("scale", [1e-3, 1.0])  # global norms of about 0.007 and 7
def test_clip_by_global_norm_is_tensorflows(scale):
    grads = random_grads(scale, seed=1)
    tensors = [torch.from_numpy(g.copy()) for g in grads]
    norm = clip_by_global_norm_(tensors, CLIP)

    expected, expected_norm = numpy_clip_by_global_norm(grads, CLIP)
    assert float(norm) == pytest.approx(expected_norm, rel=1e-6)
    assert (expected_norm > CLIP) == (scale == 1.0)  # one case clips, the other does not
    for tensor, e in zip(tensors, expected, strict=True):
        np.testing.assert_allclose(tensor.numpy(), e, rtol=1e-6)


def test_without_a_clip_norm_only_the_norm_is_computed():
    grads = random_grads(1.0, seed=2)
    tensors = [torch.from_numpy(g.copy()) for g in grads]
    norm = clip_by_global_norm_(tensors, None)
    assert float(norm) == pytest.approx(numpy_clip_by_global_norm(grads, CLIP)[1], rel=1e-6)
    for tensor, g in zip(tensors, grads, strict=True):
        assert np.array_equal(tensor.numpy(), g)


def shared(compile_step: bool) -> SharedParameters:
    params = [torch.nn.Parameter(torch.zeros(shape)) for shape in SHAPES]
    cfg = OptimConfig(kind="tf", lr=7e-4, eps=1e-5, max_grad_norm=CLIP, compile_step=compile_step)
    return SharedParameters.from_config(params, cfg)


def run(net: SharedParameters, steps: list[list[np.ndarray]]) -> list[float]:
    norms = []
    for i, grads in enumerate(steps):
        set_lr(net.optimizer, 7e-4 * (1 - i / len(steps)))
        norms.append(net.apply_gradients([torch.from_numpy(g.copy()) for g in grads]))
    return norms


def test_shared_parameters_step_with_tensorflows_clipped_rmsprop():
    steps = [random_grads(scale, seed) for seed, scale in enumerate([1.0, 1e-3, 0.3, 2.0])]
    norms = run(net := shared(compile_step=False), steps)

    thetas = [np.zeros(shape) for shape in SHAPES]
    ms = [np.ones(shape) for shape in SHAPES]
    for i, grads in enumerate(steps):
        clipped, norm = numpy_clip_by_global_norm(grads, CLIP)
        assert norms[i] == pytest.approx(norm, rel=1e-6)
        for k, g in enumerate(clipped):
            ms[k] = 0.99 * ms[k] + 0.01 * g * g
            thetas[k] = thetas[k] - 7e-4 * (1 - i / len(steps)) * g / np.sqrt(ms[k] + 1e-5)
    for p, theta, m in zip(net.params, thetas, ms, strict=True):
        np.testing.assert_allclose(p.detach().numpy(), theta, rtol=1e-5, atol=1e-9)
        np.testing.assert_allclose(net.optimizer.state[p]["square_avg"].numpy(), m, rtol=1e-6)


def test_the_compiled_step_matches_eager(compile_available):
    steps = [random_grads(scale, seed) for seed, scale in enumerate([1.0, 1e-3, 0.3, 2.0, 1e-2])]
    eager, compiled = shared(compile_step=False), shared(compile_step=True)
    assert isinstance(compiled._step, CompiledStep) and not isinstance(eager._step, CompiledStep)
    eager_norms = run(eager, steps)
    # annealing the tensor lr must not recompile; the reset forgets other tests' steps
    torch._dynamo.reset()
    with torch._dynamo.config.patch(error_on_recompile=True):
        compiled_norms = run(compiled, steps)
    assert compiled_norms == pytest.approx(eager_norms, rel=1e-6)
    for p, q in zip(compiled.params, eager.params, strict=True):
        torch.testing.assert_close(p, q)
        torch.testing.assert_close(
            compiled.optimizer.state[p]["square_avg"], eager.optimizer.state[q]["square_avg"]
        )


def test_a_step_without_gradients_moves_nothing():
    net = shared(compile_step=False)
    net.train_only([])
    assert net.apply_gradients([torch.ones(shape) for shape in SHAPES]) == 0.0
    assert all(not p.any() for p in net.params)
    assert net.updates == 1
