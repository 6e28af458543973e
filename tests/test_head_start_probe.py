"""``transfer.probe``: the head-start measurements against NumPy, its CSV and its rewind."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torch import nn

from torchrl_saev.optim import RMSpropTF
from torchrl_saev.training.head_start_probe import HeadStartProbe, layer_of, policy_stats
from torchrl_saev.training.shared_parameters import SharedParameters


class TinyNetwork(nn.Module):
    """``network(pixels) -> (logits, value)`` with a trunk, as the A3C network."""

    def __init__(self):
        super().__init__()
        self.trunk = nn.Module()
        self.trunk.fc1 = nn.Linear(4, 5)
        self.fc2 = nn.Linear(5, 3)
        self.fc3 = nn.Linear(5, 1)

    def forward(self, pixels):
        hidden = torch.relu(self.trunk.fc1(pixels))
        return self.fc2(hidden), self.fc3(hidden)


def make_probe(tmp_path, interval=100):
    torch.manual_seed(0)
    network = TinyNetwork()
    names = [n for n, _ in network.named_parameters()]
    params = list(network.parameters())
    shared = SharedParameters(params, RMSpropTF(params, lr=0.01, eps=1e-4), max_grad_norm=None)
    states = TensorDict({"pixels": torch.randn(32, 4), "action": torch.randint(3, (32,))}, [32])
    probe = HeadStartProbe(network, shared, names, states, tmp_path / "head_start.csv", interval)
    probe.attach()
    return network, shared, states, probe


def test_policy_stats_kl_is_from_the_reference():
    """KL(reference || policy), not the reverse: told apart on policies far apart."""
    reference = np.log(np.array([[0.7, 0.2, 0.1], [0.1, 0.1, 0.8]]))
    logits = np.array([[0.0, 3.0, -1.0], [2.0, 1.0, -1.0]])
    logp = logits - np.log(np.exp(logits).sum(-1, keepdims=True))
    stats = policy_stats(
        torch.tensor(logits, dtype=torch.float32),
        torch.tensor(reference, dtype=torch.float32),
        torch.tensor([1, 2]),
    )
    forward = float((np.exp(reference) * (reference - logp)).sum(-1).mean())
    reverse = float((np.exp(logp) * (logp - reference)).sum(-1).mean())
    assert abs(forward - reverse) > 0.1
    assert stats["kl"] == pytest.approx(forward, rel=1e-5)
    assert stats["entropy"] == pytest.approx(float(-(np.exp(logp) * logp).sum(-1).mean()), rel=1e-5)
    assert stats["demo_accuracy"] == 0.5  # state 0's argmax is action 1; state 1's is 0, not 2


def test_layer_names():
    assert layer_of("trunk.conv1.weight") == "conv1"
    assert layer_of("fc3.bias") == "fc3"


def test_a_row_measures_the_policy_and_each_learners_steps(tmp_path):
    network, shared, states, probe = make_probe(tmp_path)
    reference = network(states["pixels"])[0].detach().double().numpy()
    row0 = probe.row(0)
    assert row0["kl"] == pytest.approx(0.0, abs=1e-7)
    assert row0["a3c_steps"] == row0["sil_steps"] == 0
    # a fresh TF1 RMSProp: ms = 1 everywhere, every step size is lr / sqrt(1 + eps)
    assert row0["eff_step_q50"] == pytest.approx(0.01 / np.sqrt(1 + 1e-4))

    fc2_before = network.fc2.weight.detach().clone().numpy()
    grads = [torch.full_like(p, 0.5) for p in shared.params]
    shared.apply_gradients(grads, source="a3c")
    shared.apply_gradients(grads, source="a3c")
    shared.apply_gradients([g * 2 for g in grads], source="sil")
    row = probe.row(100)

    logits = network(states["pixels"])[0].detach().double().numpy()
    logp = logits - logits.max(-1, keepdims=True)
    logp = logp - np.log(np.exp(logp).sum(-1, keepdims=True))
    ref = reference - reference.max(-1, keepdims=True)
    ref = ref - np.log(np.exp(ref).sum(-1, keepdims=True))
    assert row["entropy"] == pytest.approx(float(-(np.exp(logp) * logp).sum(-1).mean()), rel=1e-5)
    # a KL of ~7e-5 is a difference of nearly equal log-probabilities: its float32 error
    # is absolute, a few ulps of the log-probabilities' size, whatever the KL's size
    kl_tolerance = 8 * float(np.finfo(np.float32).eps) * max(np.abs(ref).max(), np.abs(logp).max())
    kl = float((np.exp(ref) * (ref - logp)).sum(-1).mean())
    assert kl > 10 * kl_tolerance  # the policy moved measurably
    assert row["kl"] == pytest.approx(kl, abs=kl_tolerance)
    accuracy = float((logits.argmax(-1) == states["action"].numpy()).mean())
    assert row["demo_accuracy"] == pytest.approx(accuracy)
    assert (row["a3c_steps"], row["sil_steps"]) == (2, 1)

    # fc2 (weight 3x5, bias 3): gradient norm sqrt(18) * 0.5 per step; the first A3C
    # step's change, from ms_1 = 0.99 + 0.01 g^2, is lr g / sqrt(ms_1 + eps) per entry
    g = 0.5
    assert row["a3c_grad_fc2"] == pytest.approx(np.sqrt(18) * g)
    ms1 = 0.99 + 0.01 * g**2
    ms2 = 0.99 * ms1 + 0.01 * g**2
    first, second = 0.01 * g / np.sqrt(ms1 + 1e-4), 0.01 * g / np.sqrt(ms2 + 1e-4)
    assert row["a3c_update_fc2"] == pytest.approx(np.sqrt(18) * (first + second) / 2, rel=1e-4)
    assert row["a3c_step_fc2"] == pytest.approx((first + second) / 2 / g, rel=1e-4)
    assert row["sil_grad_fc2"] == pytest.approx(np.sqrt(18) * 2 * g)
    assert not np.allclose(network.fc2.weight.detach().numpy(), fc2_before)
    # the sums start again after a row
    assert probe.row(200)["a3c_steps"] == 0


def test_without_updates_nothing_observes_the_steps_and_a_row_holds_the_policy(tmp_path):
    network, shared, states, full = make_probe(tmp_path)
    names = [n for n, _ in network.named_parameters()]
    lean = HeadStartProbe(network, shared, names, states, tmp_path / "lean.csv", 100, updates=False)
    lean.attach()
    assert shared.observers == [full.observe]  # the lean probe copies no parameters
    shared.apply_gradients([torch.full_like(p, 0.5) for p in shared.params], source="a3c")
    expected = {k: v for k, v in full.row(100).items() if k in lean.columns()}
    assert lean.columns() == [
        "step",
        "entropy",
        "kl",
        "demo_accuracy",
        "eff_step_q05",
        "eff_step_q50",
        "eff_step_q95",
    ]
    assert lean.row(100) == expected
    assert expected["kl"] > 0


def test_rows_go_to_the_csv_every_interval_and_a_resume_rewinds_them(tmp_path):
    network, shared, states, probe = make_probe(tmp_path, interval=100)
    for step in (0, 40, 80, 120, 160, 200, 240, 320):
        probe.after_batch(step)
    with open(tmp_path / "head_start.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["step"]) for r in rows] == [0, 120, 200, 320]
    assert list(rows[0]) == probe.columns()

    probe.rewind(200)  # the checkpoint's step: its own row stays, the next is at 300
    with open(tmp_path / "head_start.csv") as f:
        assert [int(r["step"]) for r in csv.DictReader(f)] == [0, 120, 200]
    probe.after_batch(240)
    probe.after_batch(300)
    with open(tmp_path / "head_start.csv") as f:
        assert [int(r["step"]) for r in csv.DictReader(f)] == [0, 120, 200, 300]


def test_names_must_match_the_shared_parameters(tmp_path):
    network = TinyNetwork()
    params = list(network.parameters())
    shared = SharedParameters(params, RMSpropTF(params, lr=0.01), max_grad_norm=None)
    states = TensorDict({"pixels": torch.randn(2, 4), "action": torch.zeros(2).long()}, [2])
    with pytest.raises(ValueError, match="names"):
        HeadStartProbe(network, shared, ["fc2.weight"], states, tmp_path / "h.csv", 100)


def test_the_step_quantiles_see_the_mean_square_floor(tmp_path):
    network, shared, states, probe = make_probe(tmp_path)
    for p in shared.params:  # a decayed mean square everywhere
        shared.optimizer.state[p]["square_avg"] = torch.full_like(p, 1e-6)
    assert probe.row(0)["eff_step_q50"] == pytest.approx(0.01 / np.sqrt(1e-6 + 1e-4), rel=1e-5)
    shared.optimizer.param_groups[0]["square_avg_floor"] = torch.tensor(1e-2)
    assert probe.row(0)["eff_step_q50"] == pytest.approx(0.01 / np.sqrt(1e-2 + 1e-4), rel=1e-5)
