"""DemoSupervisedLoss against its formula in NumPy: the demonstrators' actions' negative
log-likelihood on the demonstration rows of a batch, times its coefficient."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical
from torchrl.modules import ProbabilisticActor

from torchrl_saev.objectives import DemoSupervisedLoss
from torchrl_saev.objectives import demo_supervised as module


class Counting(nn.Linear):
    calls = 0

    def forward(self, x):
        Counting.calls += 1
        return super().forward(x)


def actor() -> ProbabilisticActor:
    torch.manual_seed(0)
    net = Counting(4, 3)
    return ProbabilisticActor(
        TensorDictModule(net, in_keys=["observation"], out_keys=["logits"]),
        in_keys=["logits"],
        distribution_class=Categorical,
    )


def batch(is_demo) -> TensorDict:
    generator = torch.Generator().manual_seed(1)
    n = len(is_demo)
    return TensorDict(
        {
            "observation": torch.randn(n, 4, generator=generator),
            "action": torch.randint(3, (n,), generator=generator),
            "is_demo": torch.tensor(is_demo),
        },
        [n],
    )


def reference(policy: ProbabilisticActor, data: TensorDict, coeff: float) -> float:
    linear = policy.module[0].module
    w, b = linear.weight.detach().double().numpy(), linear.bias.detach().double().numpy()
    x = data["observation"].double().numpy()
    logits = x @ w.T + b
    top = logits.max(1, keepdims=True)
    logp = logits - top - np.log(np.exp(logits - top).sum(1, keepdims=True))
    nll = -logp[np.arange(len(x)), data["action"].numpy()]
    d = data["is_demo"].numpy().astype(float)
    return coeff * float((d * nll).sum() / max(1.0, d.sum()))


def test_the_loss_is_the_demonstrations_nll_times_its_coefficient():
    policy = actor()
    data = batch([True, False, True, True, False, False, True, False])
    out = DemoSupervisedLoss(policy, demo_coeff=0.3)(data)
    expected = reference(policy, data, 0.3)
    assert float(out["loss_demo_supervised"]) == pytest.approx(expected, rel=1e-6)
    assert float(out["demo_nll"]) == pytest.approx(expected / 0.3, rel=1e-6)
    assert int(out["demo_count"]) == 4
    # the agent's own rows weigh nothing: changing their actions changes nothing
    data["action"][~data["is_demo"]] = (data["action"][~data["is_demo"]] + 1) % 3
    assert float(DemoSupervisedLoss(policy, demo_coeff=0.3)(data)["loss_demo_supervised"]) == (
        pytest.approx(expected, rel=1e-6)
    )


def test_its_gradient_reaches_the_policy():
    policy = actor()
    out = DemoSupervisedLoss(policy, demo_coeff=1.0)(batch([True, False, True]))
    out["loss_demo_supervised"].backward()
    grads = [p.grad for p in policy.parameters()]
    assert all(g is not None and g.abs().sum() > 0 for g in grads)


@pytest.mark.parametrize(("is_demo", "coeff"), [([False, False], 1.0), ([True, True], 0.0)])
def test_nothing_runs_without_demonstrations_or_weight(is_demo, coeff):
    policy = actor()
    loss = DemoSupervisedLoss(policy, demo_coeff=coeff)
    before = Counting.calls
    out = loss(batch(is_demo))
    assert Counting.calls == before  # the policy did not run
    assert float(out["loss_demo_supervised"]) == 0.0 and out["demo_nll"].isnan()
    assert int(out["demo_count"]) == sum(is_demo)


def test_the_coefficient_is_scheduled_in_place():
    loss = DemoSupervisedLoss(actor(), demo_coeff=1.0)
    buffer = loss.demo_coeff
    loss.demo_coeff = 0.25
    assert loss.demo_coeff is buffer and float(buffer) == 0.25
    with pytest.raises(ValueError, match="demo_coeff must be >= 0"):
        DemoSupervisedLoss(actor(), demo_coeff=-1.0)


def test_the_docstring_example_runs():
    assert doctest.testmod(module).failed == 0
