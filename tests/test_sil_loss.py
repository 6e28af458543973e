"""SILLoss: hand-computed values, masking, options, and use beside TorchRL's A2CLoss."""

from __future__ import annotations

import math

import pytest
import torch
from tabular import tabular_actor_critic
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical
from torchrl.modules import ProbabilisticActor, ValueOperator

from torchrl_saev.functional import paper_value_transform, transformed_episode_return
from torchrl_saev.objectives import SILLoss

# One state per sample (one-hot observations), so the gradient on a state's
# column of the tabular weights is that sample's contribution alone.
LOGITS = torch.tensor(
    [
        [0.5, -1.0, 2.0],
        [1.0, 1.0, 0.0],
        [-0.5, 0.3, 0.1],
        [2.0, 0.0, -2.0],
        [0.0, 0.7, -0.3],
        [-1.0, -1.0, 1.5],
    ]
)
VALUES = torch.tensor([0.4, -1.2, 2.5, 0.8, 3.0, -0.5])
ACTIONS = torch.tensor([0, 2, 1, 1, 0, 2])
# G > V for samples 0, 1, 3; G == V for 4 and G < V for 2, 5: three valid.
RETURNS = torch.tensor([1.9, 3.0, 1.0, 0.9, 3.0, -2.0])
VALID = torch.tensor([True, True, False, True, False, False])


def h(z: torch.Tensor) -> torch.Tensor:
    return torch.sign(z) * (torch.sqrt(z.abs() + 1) - 1) + 1e-2 * z


def tabular(values: torch.Tensor = VALUES) -> tuple[ProbabilisticActor, ValueOperator]:
    return tabular_actor_critic(LOGITS, values)


def samples(returns: torch.Tensor = RETURNS) -> TensorDict:
    return TensorDict(
        {"observation": torch.eye(6), "action": ACTIONS, "return": returns[:, None].clone()},
        [6],
    )


def log_pi() -> torch.Tensor:
    return torch.log_softmax(LOGITS, -1).gather(-1, ACTIONS[:, None]).squeeze(-1)


def entropies() -> torch.Tensor:
    log_p = torch.log_softmax(LOGITS, -1)
    return -(log_p.exp() * log_p).sum(-1)


def test_values_match_hand_computation():
    actor, critic = tabular()
    data = samples()
    out = SILLoss(actor, critic)(data)
    gap = (RETURNS - VALUES).clamp_min(0)
    assert (gap > 0).tolist() == VALID.tolist()
    # three valid samples: 0, 1, 3
    policy = -(log_pi() * gap)[VALID].sum() / 3
    value = 0.5 * (0.5 * gap**2).sum() / 3
    assert out["loss_sil_policy"].item() == pytest.approx(policy.item(), rel=1e-6)
    assert out["loss_sil_value"].item() == pytest.approx(value.item(), rel=1e-6)
    assert out["sil_valid_fraction"].item() == pytest.approx(0.5)
    assert out["sil_advantage"].item() == pytest.approx((1.5 + 4.2 + 0.1) / 3, rel=1e-6)
    torch.testing.assert_close(data["sil_priority"], gap[:, None])
    assert not data["sil_priority"].requires_grad
    assert set(out.keys()) == {
        "loss_sil_policy",
        "loss_sil_value",
        "sil_valid_fraction",
        "sil_advantage",
    }


def grads(actor, critic) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-state gradients of the tabular logits ``[6, 3]`` and values ``[6]`` (0 if unused)."""
    policy, value = actor.module[0].module.weight, critic.module.weight
    policy_grad = torch.zeros_like(policy) if policy.grad is None else policy.grad
    value_grad = torch.zeros_like(value) if value.grad is None else value.grad
    return policy_grad.T.clone(), value_grad[0].clone()


def test_samples_with_return_below_value_give_no_gradient():
    actor, critic = tabular()
    out = SILLoss(actor, critic)(samples())
    (out["loss_sil_policy"] + out["loss_sil_value"]).backward()
    policy_grad, value_grad = grads(actor, critic)
    # exactly zero on the states of the G <= V samples, non-zero on the others
    assert torch.count_nonzero(policy_grad[~VALID]) == 0
    assert torch.count_nonzero(value_grad[~VALID]) == 0
    assert (policy_grad[VALID].abs().sum(-1) > 0).all()
    assert (value_grad[VALID] != 0).all()
    # lowering G further for them changes nothing
    actor2, critic2 = tabular()
    lowered = RETURNS.where(VALID, RETURNS - 100.0)
    out2 = SILLoss(actor2, critic2)(samples(lowered))
    (out2["loss_sil_policy"] + out2["loss_sil_value"]).backward()
    for got, expected in zip(grads(actor2, critic2), (policy_grad, value_grad), strict=True):
        torch.testing.assert_close(got, expected)
    # hand gradient of the value term: d/dV 0.5 * 0.5 (G - V)^2 / 3 = -0.5 (G - V) / 3
    gap = (RETURNS - VALUES).clamp_min(0)
    actor3, critic3 = tabular()
    SILLoss(actor3, critic3)(samples())["loss_sil_value"].backward()
    torch.testing.assert_close(grads(actor3, critic3)[1], -0.5 * gap / 3)


def test_value_coeff_and_normalisation_by_count():
    actor, critic = tabular()
    base = SILLoss(actor, critic)(samples())
    scaled = SILLoss(actor, critic, value_coeff=0.1)(samples())
    assert scaled["loss_sil_value"].item() == pytest.approx(
        base["loss_sil_value"].item() * 0.1 / 0.5, rel=1e-6
    )
    assert scaled["loss_sil_policy"].item() == pytest.approx(base["loss_sil_policy"].item())
    # the normaliser is the valid count (3), floored at min_count
    for min_count, divisor in ((2, 3), (3, 3), (10, 10)):
        out = SILLoss(actor, critic, min_count=min_count)(samples())
        for name in ("loss_sil_policy", "loss_sil_value", "sil_advantage"):
            assert out[name].item() == pytest.approx(base[name].item() * 3 / divisor, rel=1e-6)
    # nothing valid: zero losses, no division by zero
    none_valid = SILLoss(actor, critic)(samples(VALUES - 1.0))
    assert none_valid["loss_sil_policy"].item() == 0.0
    assert none_valid["loss_sil_value"].item() == 0.0
    assert none_valid["sil_valid_fraction"].item() == 0.0


def test_reductions():
    actor, critic = tabular()
    per_sample = SILLoss(actor, critic, reduction="none")(samples())
    summed = SILLoss(actor, critic, reduction="sum")(samples())
    mean = SILLoss(actor, critic, reduction="mean")(samples())
    base = SILLoss(actor, critic)(samples())
    for name in ("loss_sil_policy", "loss_sil_value"):
        assert per_sample[name].shape == (6, 1)
        assert torch.count_nonzero(per_sample[name][~VALID]) == 0
        assert summed[name].item() == pytest.approx(base[name].item() * 3, rel=1e-6)
        assert mean[name].item() == pytest.approx(base[name].item() * 3 / 6, rel=1e-6)


def test_transformed_returns_and_values():
    """The same data with G and V in h-space: same samples count, h-space magnitudes."""
    actor, critic = tabular()
    plain = SILLoss(actor, critic)(samples())
    actor_h, critic_h = tabular(h(VALUES))
    data_h = samples(h(RETURNS))
    transformed = SILLoss(actor_h, critic_h)(data_h)
    gap_h = (h(RETURNS) - h(VALUES)).clamp_min(0)
    assert ((gap_h > 0) == VALID).all()  # h is increasing: same valid samples
    assert transformed["sil_valid_fraction"].item() == plain["sil_valid_fraction"].item()
    policy = -(log_pi() * gap_h).sum() / 3
    value = 0.5 * (0.5 * gap_h**2).sum() / 3
    assert transformed["loss_sil_policy"].item() == pytest.approx(policy.item(), rel=1e-5)
    assert transformed["loss_sil_value"].item() == pytest.approx(value.item(), rel=1e-5)
    # h compresses: the transformed advantages and losses are smaller here
    assert transformed["loss_sil_value"] < 0.5 * plain["loss_sil_value"]
    torch.testing.assert_close(data_h["sil_priority"], gap_h[:, None])


def test_advantage_clip():
    clip = 1.0
    actor, critic = tabular()
    data = samples()
    out = SILLoss(actor, critic, advantage_clip=clip)(data)
    gap = (RETURNS - VALUES).clamp_min(0)  # valid gaps 1.5, 4.2, 0.1
    clipped = gap.clamp_max(clip)
    policy = -(log_pi() * clipped).sum() / 3
    # Huber at threshold 1: 1 * (1.5 - 0.5), 1 * (4.2 - 0.5), 0.5 * 0.1^2
    value = 0.5 * (1.0 + 3.7 + 0.005) / 3
    assert out["loss_sil_policy"].item() == pytest.approx(policy.item(), rel=1e-6)
    assert out["loss_sil_value"].item() == pytest.approx(value, rel=1e-5)
    assert out["sil_advantage"].item() == pytest.approx(clipped.sum().item() / 3, rel=1e-6)
    torch.testing.assert_close(data["sil_priority"], clipped[:, None])
    # the value gradient is the clipped advantage, as in the original code
    out["loss_sil_value"].backward()
    torch.testing.assert_close(grads(actor, critic)[1], -0.5 * clipped / 3)


def test_max_nlogp_caps_the_value_with_a_straight_through_gradient():
    cap = 1.8
    nlogp = -log_pi()
    assert (nlogp[VALID] > cap).sum() == 2  # the cap bites on two valid samples
    actor, critic = tabular()
    out = SILLoss(actor, critic, max_nlogp=cap)(samples())
    gap = (RETURNS - VALUES).clamp_min(0)
    assert out["loss_sil_policy"].item() == pytest.approx(
        (nlogp.clamp_max(cap) * gap).sum().item() / 3, rel=1e-6
    )
    out["loss_sil_policy"].backward()
    actor_ref, critic_ref = tabular()
    SILLoss(actor_ref, critic_ref)(samples())["loss_sil_policy"].backward()
    torch.testing.assert_close(grads(actor, critic)[0], grads(actor_ref, critic_ref)[0])


def test_entropy_bonus_over_valid_samples():
    actor, critic = tabular()
    assert "loss_sil_entropy" not in SILLoss(actor, critic).out_keys
    loss = SILLoss(actor, critic, entropy_coeff=0.01)
    out = loss(samples())
    assert "loss_sil_entropy" in loss.out_keys
    expected = -0.01 * entropies()[VALID].sum() / 3
    assert out["loss_sil_entropy"].item() == pytest.approx(expected.item(), rel=1e-6)


def test_importance_weights():
    weight = torch.tensor([2.0, 0.5, 7.0, 1.0, 3.0, 9.0])
    actor, critic = tabular()
    data = samples()
    data["priority_weight"] = weight  # [N], as TorchRL's prioritized buffers give it
    out = SILLoss(actor, critic)(data)
    gap = (RETURNS - VALUES).clamp_min(0)
    policy = -(weight * log_pi() * gap).sum() / 3
    value = 0.5 * (weight * 0.5 * gap**2).sum() / 3
    assert out["loss_sil_policy"].item() == pytest.approx(policy.item(), rel=1e-6)
    assert out["loss_sil_value"].item() == pytest.approx(value.item(), rel=1e-6)
    # the count is not weighted
    assert out["sil_advantage"].item() == pytest.approx(gap.sum().item() / 3, rel=1e-6)


def test_set_keys_and_bad_input():
    actor, _ = tabular()
    value = nn.Linear(6, 1, bias=False)
    with torch.no_grad():
        value.weight.copy_(VALUES[None])
    critic = ValueOperator(value, in_keys=["observation"], out_keys=["v"])
    loss = SILLoss(actor, critic)
    loss.set_keys(returns="G", action="a", value="v", priority_weight="w", priority="prio")
    data = samples().rename_key_("return", "G").rename_key_("action", "a")
    data["w"] = torch.ones(6, 1)
    out = loss(data)
    reference = SILLoss(*tabular())(samples())
    for name in reference.keys():
        assert out[name].item() == pytest.approx(reference[name].item(), rel=1e-6), name
    assert "prio" in data.keys() and "sil_priority" not in data.keys()
    assert set(loss.in_keys) == {"observation", "a", "G"}

    with pytest.raises(KeyError, match="return"):
        SILLoss(*tabular())(samples().exclude("return"))
    bad = samples()
    bad["return"] = torch.zeros(6, 2)
    with pytest.raises(ValueError, match="'return' must be shaped"):
        SILLoss(*tabular())(bad)
    with pytest.raises(KeyError, match="observation"):
        SILLoss(*tabular())(samples().exclude("observation"))
    with pytest.raises(ValueError, match="reduction"):
        SILLoss(*tabular(), reduction="avg")
    with pytest.raises(ValueError, match="min_count"):
        SILLoss(*tabular(), min_count=0)


def finished_episodes(data: TensorDict, pending: list[TensorDict]) -> list[TensorDict]:
    """Splits a ``[T]`` collector batch at ``done``; returns the episodes that
    ended, keeping the unfinished tail in ``pending``."""
    done = data["next", "done"].squeeze(-1).nonzero().squeeze(-1).tolist()
    episodes, start = [], 0
    for end in done:
        episodes.append(torch.cat([*pending, data[start : end + 1]]))
        pending.clear()
        start = end + 1
    if start < data.shape[0]:
        pending.append(data[start:])
    return episodes


def test_beside_torchrl_a2c_loss_on_cartpole():
    """A plain TorchRL loop: A2CLoss on each batch plus SILLoss on a replay buffer
    of finished episodes with h-transformed returns, one shared trunk."""
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, ReplayBuffer
    from torchrl.envs import GymEnv
    from torchrl.modules import MLP, ActorValueOperator
    from torchrl.objectives import A2CLoss, ValueEstimators

    torch.manual_seed(0)
    torch.set_num_threads(1)
    env = GymEnv("CartPole-v1", categorical_action_encoding=True)
    env.set_seed(0)
    trunk = TensorDictModule(
        MLP(in_features=4, out_features=32, num_cells=[32], activate_last_layer=True),
        in_keys=["observation"],
        out_keys=["hidden"],
    )
    policy_head = ProbabilisticActor(
        TensorDictModule(nn.Linear(32, 2), in_keys=["hidden"], out_keys=["logits"]),
        in_keys=["logits"],
        distribution_class=Categorical,
        spec=env.action_spec,
    )
    value_head = ValueOperator(nn.Linear(32, 1), in_keys=["hidden"])
    actor_critic = ActorValueOperator(trunk, policy_head, value_head)
    actor = actor_critic.get_policy_operator()
    a2c = A2CLoss(actor, actor_critic.get_value_operator(), loss_critic_type="l2")
    a2c.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=1.0)
    transform = paper_value_transform()
    # SIL's critic is the bare value head on the actor's features, as in our A3C network
    sil = SILLoss(actor, value_head, value_coeff=0.1)
    optim = torch.optim.Adam(actor_critic.parameters(), lr=1e-3)
    memory = ReplayBuffer(storage=LazyTensorStorage(10_000), batch_size=64)
    collector = Collector(
        env, actor, frames_per_batch=100, total_frames=800, auto_register_policy_transforms=False
    )
    pending: list[TensorDict] = []
    sil_steps = 0
    for data in collector:
        for episode in finished_episodes(data, pending):
            episode["return"] = transformed_episode_return(
                episode["next", "reward"],
                episode["next", "terminated"],
                gamma=0.99,
                value_transform=transform,
            )
            memory.extend(episode.select("observation", "action", "return"))
        out = a2c(data)
        total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
        if len(memory) > 0:
            sampled = memory.sample()
            sil_out = sil(sampled)
            assert all(math.isfinite(v.item()) for v in sil_out.values()), sil_out.to_dict()
            assert sampled["sil_priority"].shape == (64, 1)
            sil_loss = sil_out["loss_sil_policy"] + sil_out["loss_sil_value"]
            # SIL alone trains the shared trunk and both heads
            params = list(actor_critic.parameters())
            sil_grads = torch.autograd.grad(sil_loss, params, retain_graph=True)
            assert all(g.abs().sum() > 0 for g in sil_grads)
            total = total + sil_loss
            sil_steps += 1
        assert math.isfinite(total.item())
        optim.zero_grad()
        total.backward()
        optim.step()
    collector.shutdown()
    assert sil_steps >= 5
    assert len(memory) > 0 and memory[:]["return"].max() > h(torch.tensor(5.0))
