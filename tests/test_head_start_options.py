"""The ``transfer`` options beyond the paper, against NumPy written out."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical
from torchrl.modules import ProbabilisticActor

from torchrl_saev.objectives import DemoSupervisedLoss, TransferKLLoss
from torchrl_saev.optim import RMSpropTF
from torchrl_saev.settings.typed import typed_settings
from torchrl_saev.train import CONF_DIR
from torchrl_saev.training.config import HeadStartConfig
from torchrl_saev.training.head_start_schedule import (
    HeadStartSchedule,
    demo_coeff_at,
    kl_coeff_at,
    lr_scale_at,
)
from torchrl_saev.training.resume import flat_leaves
from torchrl_saev.training.shared_parameters import SharedParameters


def np_kl(reference_logits: np.ndarray, logits: np.ndarray) -> float:
    def log_softmax(x):
        x = x - x.max(-1, keepdims=True)
        return x - np.log(np.exp(x).sum(-1, keepdims=True))

    p_log, q_log = log_softmax(reference_logits), log_softmax(logits)
    return float((np.exp(p_log) * (p_log - q_log)).sum(-1).mean())


def linear_actor(in_features=4, actions=3) -> ProbabilisticActor:
    net = TensorDictModule(
        nn.Linear(in_features, actions), in_keys=["observation"], out_keys=["logits"]
    )
    return ProbabilisticActor(net, in_keys=["logits"], distribution_class=Categorical)


@pytest.mark.parametrize(
    ("step", "expected"), [(0, 0.2), (2_500, 0.15), (10_000, 0.0), (20_000, 0.0)]
)
def test_kl_coeff_decays_linearly_to_zero(step, expected):
    config = HeadStartConfig(kl_coeff=0.2, kl_decay_steps=10_000)
    assert kl_coeff_at(config, step) == pytest.approx(0.2 * max(0.0, 1 - step / 10_000))
    assert kl_coeff_at(config, step) == pytest.approx(expected)
    assert kl_coeff_at(HeadStartConfig(kl_coeff=0.2), 10**9) == 0.2  # no decay: constant


def test_lr_scale_holds_for_its_steps_only():
    config = HeadStartConfig(lr_scale=0.1, lr_scale_steps=20_000)
    assert [lr_scale_at(config, s) for s in (0, 19_999, 20_000)] == [0.1, 0.1, 1.0]


def test_transfer_kl_is_the_kl_from_the_reference_policy():
    torch.manual_seed(0)
    actor = linear_actor()
    loss = TransferKLLoss(actor, kl_coeff=0.3)
    loss.set_reference()
    batch = TensorDict({"observation": torch.randn(16, 4)}, [16])
    layer = actor.module[0].module
    reference_logits = layer(batch["observation"]).detach().numpy()
    assert float(loss(batch)["loss_transfer_kl"].detach()) == pytest.approx(0.0, abs=1e-7)

    with torch.no_grad():
        layer.weight.add_(torch.randn_like(layer.weight))
    logits = layer(batch["observation"]).detach().numpy()
    out = loss(batch)
    kl = np_kl(reference_logits, logits)
    assert float(out["transfer_kl"]) == pytest.approx(kl, rel=1e-5)
    assert float(out["loss_transfer_kl"]) == pytest.approx(0.3 * kl, rel=1e-5)

    out["loss_transfer_kl"].backward()
    assert layer.weight.grad is not None and layer.weight.grad.abs().sum() > 0
    assert all(p.grad is None for p in loss.reference.parameters())
    assert list(loss.parameters()) == list(actor.parameters())  # the copy is no parameter

    loss.kl_coeff = 0.1  # TorchRL's in-place update of a schedulable coefficient
    assert float(loss(batch)["loss_transfer_kl"]) == pytest.approx(0.1 * kl, rel=1e-5)


def test_transfer_kl_runs_neither_network_once_its_coefficient_is_0():
    actor = linear_actor()
    loss = TransferKLLoss(actor, kl_coeff=1.0)
    loss.set_reference()
    calls = []
    for network in (actor, loss.reference):
        network.module[0].module.register_forward_hook(lambda *_: calls.append(1))
    batch = TensorDict({"observation": torch.randn(8, 4)}, [8])
    loss(batch)
    assert len(calls) == 2
    loss.kl_coeff = 0.0  # the end of its decay
    out = loss(batch)
    assert len(calls) == 2
    assert float(out["loss_transfer_kl"]) == 0.0 and not out["loss_transfer_kl"].requires_grad
    assert math.isnan(float(out["transfer_kl"]))


def test_an_adaptive_transfer_kl_doubles_or_halves_its_coefficient_about_its_target():
    torch.manual_seed(0)
    actor = linear_actor()
    loss = TransferKLLoss(actor, kl_coeff=0.5, kl_target=0.02)
    loss.set_reference()
    batch = TensorDict({"observation": torch.randn(16, 4)}, [16])
    layer = actor.module[0].module
    out = loss(batch)  # no move yet: KL 0 < 0.02 / 1.5, halved after this forward
    assert float(out["loss_transfer_kl"]) == 0.0 and float(loss.kl_coeff) == 0.25
    with torch.no_grad():
        layer.bias.add_(torch.tensor([2.0, 0.0, -2.0]))
    out = loss(batch)
    kl = float(out["transfer_kl"])
    assert kl > 1.5 * 0.02
    assert float(out["loss_transfer_kl"]) == pytest.approx(0.25 * kl)  # measured at 0.25
    assert float(loss.kl_coeff) == 0.5  # then doubled
    out["loss_transfer_kl"].backward()  # the in-place adaptation left the graph intact
    assert layer.weight.grad is not None
    loss.kl_target = kl  # within [target / 1.5, 1.5 target]: kept
    loss(batch)
    assert float(loss.kl_coeff) == 0.5
    loss.eval()  # adapted in training mode only
    loss.kl_target = 10 * kl
    loss(batch)
    assert float(loss.kl_coeff) == 0.5
    loss.train()
    for _ in range(200):  # halved again and again, never to 0
        loss(batch)
    assert float(loss.kl_coeff) == pytest.approx(TransferKLLoss.ADAPTED_RANGE[0], rel=1e-6)
    with pytest.raises(ValueError, match="kl_target"):
        TransferKLLoss(actor, kl_coeff=0.0, kl_target=0.02)


def test_the_schedule_leaves_an_adaptive_coefficient_alone():
    body, head, shared = shared_pair()
    kl = TransferKLLoss(linear_actor(), kl_coeff=0.4, kl_target=0.02)
    config = HeadStartConfig(kl_coeff=0.4, kl_target=0.02)
    schedule = HeadStartSchedule(config, shared, head.parameters(), alpha=0.99, kl_loss=kl)
    kl.kl_coeff = 3.0  # as adapted
    schedule.apply(5000)
    assert float(kl.kl_coeff) == 3.0


def test_transfer_kl_reference_round_trips_through_its_state():
    actor = linear_actor()
    loss = TransferKLLoss(actor)
    loss.set_reference()
    state = loss.reference_state()
    with torch.no_grad():  # not the same shift of every logit: that leaves the policy as it is
        actor.module[0].module.bias.add_(torch.tensor([1.0, 0.0, -1.0]))
    other = TransferKLLoss(actor)
    other.set_reference(state)
    batch = TensorDict({"observation": torch.randn(8, 4)}, [8])
    assert float(other(batch)["transfer_kl"]) == pytest.approx(float(loss(batch)["transfer_kl"]))
    assert float(other(batch)["transfer_kl"]) > 0


def shared_pair(lr=0.1, eps=1e-4, max_grad_norm=None):
    torch.manual_seed(0)
    body, head = nn.Linear(3, 2), nn.Linear(2, 1)
    params = [*body.parameters(), *head.parameters()]
    optimizer = RMSpropTF(params, lr=lr, alpha=0.99, eps=eps)
    return body, head, SharedParameters(params, optimizer, max_grad_norm)


def test_train_only_steps_the_value_head_alone_and_clips_its_gradients():
    body, head, shared = shared_pair(max_grad_norm=0.5)
    body_before = [p.detach().clone() for p in body.parameters()]
    head_before = [p.detach().clone() for p in head.parameters()]
    shared.train_only(head.parameters())
    grads = [torch.full_like(p, 2.0) for p in shared.params]
    norm = shared.apply_gradients(grads)

    head_grads = [np.full(tuple(p.shape), 2.0) for p in head.parameters()]
    head_norm = np.sqrt(sum((g**2).sum() for g in head_grads))
    assert norm == pytest.approx(head_norm)  # the frozen body's gradients are not counted
    clipped = [g * 0.5 / max(head_norm, 0.5) for g in head_grads]  # tf.clip_by_global_norm
    for p, old, g in zip(head.parameters(), head_before, clipped, strict=True):
        ms = 0.99 * 1.0 + 0.01 * g**2
        expected = old.numpy() - 0.1 * g / np.sqrt(ms + 1e-4)
        np.testing.assert_allclose(p.detach().numpy(), expected, rtol=1e-5)
    for p, old in zip(body.parameters(), body_before, strict=True):
        assert p.equal(old)
        assert p not in shared.optimizer.state  # its RMSProp state is left untouched

    shared.train_only(None)
    shared.apply_gradients(grads)
    assert not next(body.parameters()).equal(body_before[0])


def test_held_square_average_makes_plain_sgd():
    body, head, shared = shared_pair(lr=0.1, eps=1e-4)
    schedule = HeadStartSchedule(
        HeadStartConfig(hold_square_avg_steps=1000), shared, head.parameters(), alpha=0.99
    )
    schedule.apply(0)
    param = shared.params[0]
    start = param.detach().clone().numpy()
    grad = np.array([[0.3, -0.2, 0.1], [0.05, 0.0, -0.4]], dtype=np.float32)
    for _ in range(3):
        shared.apply_gradients([torch.from_numpy(grad)] + [None] * (len(shared.params) - 1))
    np.testing.assert_allclose(
        param.detach().numpy(), start - 3 * 0.1 * grad / np.sqrt(1 + 1e-4), rtol=1e-5
    )
    assert torch.equal(shared.optimizer.state[param]["square_avg"], torch.ones_like(param))

    schedule.apply(1000)  # let go: the mean square decays again
    assert shared.optimizer.param_groups[0]["alpha"] == 0.99
    shared.apply_gradients([torch.from_numpy(grad)] + [None] * (len(shared.params) - 1))
    np.testing.assert_allclose(
        shared.optimizer.state[param]["square_avg"].numpy(), 0.99 + 0.01 * grad**2, rtol=1e-6
    )


def test_the_mean_square_floor_falls_from_one_to_eps_then_goes():
    body, head, shared = shared_pair(eps=1e-4)
    config = HeadStartConfig(square_avg_floor_steps=1000)
    schedule = HeadStartSchedule(config, shared, head.parameters(), alpha=0.99, eps=1e-4)
    group = shared.optimizer.param_groups[0]
    schedule.apply(0)
    floor = group["square_avg_floor"]
    assert float(floor) == 1.0  # TF1's start value of the mean square: no bound yet
    schedule.apply(500)
    assert group["square_avg_floor"] is floor  # lowered in place: a compiled step stays
    assert float(floor) == pytest.approx(1e-2)  # eps ** (1/2)
    schedule.apply(999)
    assert float(floor) == pytest.approx(1e-4**0.999)
    schedule.apply(1000)
    assert group["square_avg_floor"] is None

    # while on, the step is lr g / sqrt(max(ms, f) + eps), on the NumPy formula
    schedule.apply(500)
    param = shared.params[0]
    grad = np.array([[0.3, -0.2, 0.1], [0.05, 0.0, -0.4]], dtype=np.float32)
    one_step = [torch.from_numpy(grad)] + [None] * (len(shared.params) - 1)
    shared.apply_gradients(one_step)
    shared.optimizer.state[param]["square_avg"].fill_(1e-6)  # decayed: the floor binds
    start = param.detach().clone().numpy()
    shared.apply_gradients(one_step)
    ms = 0.99 * 1e-6 + 0.01 * grad.astype(np.float64) ** 2
    assert ms.max() < 1e-2
    expected = start - 0.1 * grad / np.sqrt(np.maximum(ms, 1e-2) + 1e-4)
    np.testing.assert_allclose(param.detach().numpy(), expected, rtol=1e-5)


def test_schedule_sets_each_option_at_its_steps():
    body, head, shared = shared_pair()
    kl = TransferKLLoss(linear_actor(), kl_coeff=0.4)
    config = HeadStartConfig(
        critic_warmup=500, kl_coeff=0.4, kl_decay_steps=1000, lr_scale=0.1, lr_scale_steps=200
    )
    schedule = HeadStartSchedule(config, shared, head.parameters(), alpha=0.99, kl_loss=kl)
    schedule.apply(100)
    assert schedule.lr(7e-4, 100) == pytest.approx(7e-5)
    assert float(kl.kl_coeff) == pytest.approx(0.4 * 0.9)
    grads = [torch.ones_like(p) for p in shared.params]
    body_before = next(body.parameters()).detach().clone()
    shared.apply_gradients(grads)
    assert next(body.parameters()).equal(body_before)  # the critic warms up alone

    schedule.apply(600)
    assert schedule.lr(7e-4, 600) == pytest.approx(7e-4)
    assert float(kl.kl_coeff) == pytest.approx(0.4 * 0.4)
    shared.apply_gradients(grads)
    assert not next(body.parameters()).equal(body_before)
    schedule.apply(5000)
    assert float(kl.kl_coeff) == 0.0


def test_a_kl_coefficient_without_its_loss_is_refused():
    body, head, shared = shared_pair()
    with pytest.raises(ValueError, match="kl_coeff"):
        HeadStartSchedule(HeadStartConfig(kl_coeff=0.1), shared, head.parameters(), alpha=0.99)


@pytest.mark.parametrize("exp", ["mspacman", "pong"])
@pytest.mark.parametrize("transfer", ["all", "no_fc"])
def test_the_paper_runs_with_every_option_off(exp, transfer):
    """The shipped experiments with pre-training compose to the paper's method: no
    option beyond the paper is on, and nothing is probed."""
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        overrides = [f"+exp={exp}", "pretrain=sl_v", f"transfer={transfer}", "run_dir=r"]
        cfg = compose("config", overrides=overrides)
    head_start = typed_settings(cfg).transfer
    fields = [f.name for f in dataclasses.fields(HeadStartConfig)]
    assert HeadStartConfig(**{k: getattr(head_start, k) for k in fields}) == HeadStartConfig()
    # each option's off value, named here so that a new option must say what off is
    off = dict(
        critic_warmup=0,
        kl_coeff=0.0,
        kl_decay_steps=None,
        kl_target=None,
        lr_scale=1.0,
        lr_scale_steps=0,
        hold_square_avg_steps=0,
        square_avg_floor_steps=0,
        demo_coeff=0.0,
        demo_decay_steps=None,
    )
    assert {f.name for f in dataclasses.fields(HeadStartConfig)} == {*off, "probe"}
    assert {k: getattr(head_start, k) for k in off} == off
    assert head_start.probe.interval is None
    assert (cfg.optim.kind, cfg.optim.lr, cfg.loss.critic_coeff) == ("tf", 7e-4, 0.5)


CANDIDATES = sorted(p.stem for p in (Path(CONF_DIR) / "candidate").glob("*.yaml"))


@pytest.mark.parametrize("candidate", CANDIDATES)
def test_each_candidate_changes_the_head_start_options_alone(candidate):
    """The candidates (``+candidate=``) differ from the paper's method in
    ``transfer.*`` only, ``paper`` in nothing."""
    method = ["game=MsPacman", "+method=sl_v_ae_all"]
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        paper = OmegaConf.to_container(compose("config", overrides=method), resolve=False)
        cfg = compose("config", overrides=[*method, f"+candidate={candidate}"])
    changed = {
        k
        for k, v in flat_leaves(OmegaConf.to_container(cfg, resolve=False)).items()
        if flat_leaves(paper).get(k) != v
    }
    assert all(k.startswith("transfer.") for k in changed), changed
    assert bool(changed) == (candidate != "paper"), changed


def test_the_candidates_sweep_runs_each_to_300k_on_the_studys_protocol():
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose("config", overrides=["+sweep=head_start"], return_hydra_config=True)
    swept = cfg.hydra.sweeper.params["+candidate"].split(",")
    assert sorted(swept) == CANDIDATES
    assert (cfg.total_steps, cfg.optim.anneal_steps) == (300_000, 50_000_000)
    assert (cfg.eval.interval, cfg.eval.steps, cfg.eval.num_envs) == (100_000, 25_000, 1)
    # measured every 10k steps without observing each step (transfer.probe.updates)
    assert (cfg.transfer.probe.interval, cfg.transfer.probe.updates) == (10_000, False)


def test_the_demonstration_coefficient_follows_its_schedule():
    body, head, shared = shared_pair()
    demo = DemoSupervisedLoss(linear_actor(), demo_coeff=0.5)
    config = HeadStartConfig(demo_coeff=0.5, demo_decay_steps=1000)
    schedule = HeadStartSchedule(config, shared, head.parameters(), alpha=0.99, demo_loss=demo)
    for step, expected in ((0, 0.5), (250, 0.375), (1000, 0.0), (4000, 0.0)):
        schedule.apply(step)
        assert float(demo.demo_coeff) == pytest.approx(expected)
        assert demo_coeff_at(config, step) == pytest.approx(expected)
    assert demo_coeff_at(HeadStartConfig(demo_coeff=0.2), 10**7) == 0.2  # no decay: constant
    with pytest.raises(ValueError, match="demo_coeff"):
        HeadStartSchedule(config, shared, head.parameters(), alpha=0.99)


def test_an_adapted_kl_coefficient_continues_across_a_resume(tmp_path):
    from types import SimpleNamespace

    from torchrl_saev.artefacts.checkpoint import load_checkpoint, save_checkpoint
    from torchrl_saev.train import hold_transferred_policy

    def parts(extra_state):
        loss = TransferKLLoss(linear_actor(), kl_coeff=1.0, kl_target=0.02)
        return SimpleNamespace(extra_losses=[loss], extra_state=extra_state), loss

    first, loss = parts({})
    hold_transferred_policy(first)
    loss.kl_coeff = 0.125  # adapted during training
    save_checkpoint({"extra": dict(first.extra_state)}, tmp_path / "last.pt")

    resumed, again = parts(load_checkpoint(tmp_path / "last.pt")["extra"])
    hold_transferred_policy(resumed)
    assert float(again.kl_coeff) == 0.125
    assert resumed.extra_state["transfer_kl_coeff"] is again.kl_coeff  # saved as it adapts


@pytest.mark.parametrize(
    ("winner", "base"), [("sl_all_kl", "sl_all"), ("sl_v_code_all_kl", "sl_v_code_all")]
)
def test_each_kl_method_is_its_base_with_the_kl_candidate_and_turns_back_into_it(
    winner: str, base: str
):
    """``+method=sl_all_kl`` (the candidate kept after [SL]) and ``+method=sl_v_code_all_kl`` (from
    the authors' code's [SL+V]) are their base method with ``+candidate=kl_decay_500k`` to the
    last key; ``candidate=paper`` on top gives the base method back."""

    def composed(*overrides: str) -> dict:
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            cfg = compose("config", overrides=["+exp=mspacman", *overrides])
        return OmegaConf.to_container(cfg, resolve=False)

    with_kl = composed(f"+method={winner}")
    assert with_kl == composed(f"+method={base}", "+candidate=kl_decay_500k")
    transfer = with_kl["transfer"]
    assert (transfer["kl_coeff"], transfer["kl_decay_steps"]) == (1.0, 500_000)
    assert composed(f"+method={winner}", "candidate=paper") == composed(f"+method={base}")
    assert composed(f"+method={base}")["transfer"]["kl_coeff"] == 0.0


def test_the_combined_candidate_is_its_two_candidates_together():
    def transfer(*candidates: str) -> dict:
        overrides = ["+exp=mspacman", "+method=sl_all", *(f"+candidate={c}" for c in candidates)]
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            cfg = compose("config", overrides=overrides)
        return OmegaConf.to_container(cfg.transfer, resolve=False)

    paper, both = transfer(), transfer("kl_500k_ms_floor_1m")
    kl, floor = transfer("kl_decay_500k"), transfer("ms_floor_1m")
    assert both == {**kl, "square_avg_floor_steps": floor["square_avg_floor_steps"]}
    assert (both["kl_coeff"], both["kl_decay_steps"]) == (1.0, 500_000)
    assert both["square_avg_floor_steps"] == 1_000_000 != paper["square_avg_floor_steps"]
