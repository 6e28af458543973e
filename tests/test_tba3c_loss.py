"""TBA3CLoss: hand-computed values, gradient routing, keys, and learning on CartPole."""

from __future__ import annotations

import math

import pytest
import torch
from tabular import tabular_actor_critic
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch.distributions import Categorical

from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives import TBA3CLoss

GAMMA = 0.9
# A tabular policy and value over 5 states (one-hot observations), so every
# log-prob, entropy and value below can be computed by hand.
LOGITS = torch.tensor(
    [[0.5, -1.0, 2.0], [1.0, 1.0, 0.0], [-0.5, 0.3, 0.1], [2.0, 0.0, -2.0], [0.0, 0.7, -0.3]]
)
VALUES = torch.tensor([0.4, -1.2, 2.5, 0.8, 3.0])
OBS = [[0, 1, 3], [4, 2, 0]]
NEXT_OBS = [[1, 2, 4], [2, 0, 1]]
ACTIONS = [[0, 2, 1], [1, 1, 0]]
REWARDS = [[1.0, 2.0, -3.0], [0.5, 4.0, 10.0]]


def h(z: torch.Tensor) -> torch.Tensor:
    return torch.sign(z) * (torch.sqrt(z.abs() + 1) - 1) + 1e-2 * z


def h_inv(x: torch.Tensor) -> torch.Tensor:
    eps = 1e-2
    return torch.sign(x) * (
        ((torch.sqrt(1 + 4 * eps * (x.abs() + 1 + eps)) - 1) / (2 * eps)) ** 2 - 1
    )


def tabular_modules() -> tuple[TensorDictModule, TensorDictModule]:
    return tabular_actor_critic(LOGITS, VALUES)


def batch(terminated=(), truncated=()) -> TensorDict:
    """The ``[2, 3]`` segment; ``terminated``/``truncated`` list ``(row, t)`` steps."""
    term = torch.zeros(2, 3, 1, dtype=torch.bool)
    trunc = torch.zeros(2, 3, 1, dtype=torch.bool)
    for row, t in terminated:
        term[row, t] = True
    for row, t in truncated:
        trunc[row, t] = True
    eye = torch.eye(5)
    return TensorDict(
        {
            "observation": eye[torch.tensor(OBS)],
            "action": torch.tensor(ACTIONS),
            ("next", "observation"): eye[torch.tensor(NEXT_OBS)],
            ("next", "reward"): torch.tensor(REWARDS)[..., None],
            ("next", "done"): term | trunc,
            ("next", "terminated"): term,
            ("next", "truncated"): trunc,
        },
        [2, 3],
    )


def hand_targets(terminated, truncated, transform: bool) -> torch.Tensor:
    """The n-step targets by the recursion written out, per row, backwards."""
    target = torch.zeros(2, 3, 1)
    for row in range(2):
        future = VALUES[NEXT_OBS[row][2]]
        for t in (2, 1, 0):
            if (row, t) in truncated:
                future = VALUES[NEXT_OBS[row][t]]
            if (row, t) in terminated:
                future = torch.tensor(0.0)
            reward = torch.tensor(REWARDS[row][t])
            future = h(reward + GAMMA * h_inv(future)) if transform else reward + GAMMA * future
            target[row, t, 0] = future
    return target


def hand_losses(target: torch.Tensor) -> dict[str, float]:
    obs, actions = torch.tensor(OBS), torch.tensor(ACTIONS)
    log_p = torch.log_softmax(LOGITS[obs], -1)
    chosen = log_p.gather(-1, actions[..., None])
    entropy = -(log_p.exp() * log_p).sum(-1)
    error = target - VALUES[obs][..., None]
    return {
        "loss_objective": float(-(chosen * error).mean()),
        "loss_entropy": float(-0.01 * entropy.mean()),
        "loss_critic": float(0.5 * (0.5 * error**2).mean()),
        "entropy": float(entropy.mean()),
        "value_target": float(target.mean()),
    }


CASES = {
    "terminal inside": ([(0, 1)], []),
    "terminal and truncation inside": ([(0, 1)], [(1, 0)]),
    "terminal last": ([(0, 2)], []),
}


@pytest.mark.parametrize("transform", [False, True], ids=["plain", "h"])
@pytest.mark.parametrize("case", list(CASES))
def test_values_match_hand_computation(case, transform):
    terminated, truncated = CASES[case]
    actor, critic = tabular_modules()
    loss = TBA3CLoss(actor, critic).make_value_estimator(
        gamma=GAMMA, value_transform=paper_value_transform() if transform else None
    )
    data = batch(terminated, truncated)
    out = loss(data)
    target = hand_targets(terminated, truncated, transform)
    torch.testing.assert_close(data["value_target"], target)
    for name, expected in hand_losses(target).items():
        assert out[name].item() == pytest.approx(expected, rel=1e-5), name
    assert out.batch_size == torch.Size([])


def test_hand_reference_is_not_degenerate():
    # the h targets differ from the plain ones, so the h cases test something
    plain = hand_targets([(0, 1)], [], transform=False)
    transformed = hand_targets([(0, 1)], [], transform=True)
    assert (plain - transformed).abs().max() > 1.0
    # terminal at (0, 1): the target there is the bare (transformed) reward
    assert transformed[0, 1, 0].item() == pytest.approx(h(torch.tensor(2.0)).item())


@pytest.mark.parametrize(
    "terminated, truncated, next_batch",
    [
        ([(0, 1)], [], 2),  # one next state per row
        ([(0, 1)], [(1, 0)], 3),  # plus the truncated step
        ([(0, 2)], [], 1),  # no bootstrap after a terminal
        ([(0, 2), (1, 2)], [], None),  # none at all
    ],
)
def test_next_state_values_only_where_needed(terminated, truncated, next_batch):
    actor, critic = tabular_modules()
    seen = []
    critic.module.register_forward_hook(lambda m, args, out: seen.append(tuple(args[0].shape)))
    TBA3CLoss(actor, critic).make_value_estimator(gamma=GAMMA)(batch(terminated, truncated))
    # one pass over the 2 x 3 states and the next states the targets use
    assert seen == [(6 + (next_batch or 0), 5)]
    # an estimator given its own value network computes the next states apart
    seen.clear()
    loss = TBA3CLoss(actor, critic).make_value_estimator(gamma=GAMMA, value_network=critic)
    loss(batch(terminated, truncated))
    expected = [] if next_batch is None else [(next_batch, 5)]
    assert seen == [(2, 3, 5), *expected]


def test_sum_and_none_reductions():
    actor, critic = tabular_modules()
    mean, total, per_step = (
        TBA3CLoss(actor, critic, reduction=reduction).make_value_estimator(gamma=GAMMA)(
            batch([(0, 1)])
        )
        for reduction in ("mean", "sum", "none")
    )
    for name in ("loss_objective", "loss_entropy", "loss_critic"):
        assert total[name].item() == pytest.approx(6 * mean[name].item(), rel=1e-5)
        assert per_step[name].shape == (2, 3)
        assert per_step[name].mean().item() == pytest.approx(mean[name].item(), rel=1e-5)


@pytest.fixture(scope="module")
def a3c():
    """The paper's network on small 36x36 inputs (same layers, faster); tests
    only read gradients, so one instance is shared and its gradients reset."""
    torch.manual_seed(0)
    return make_a3c_modules(num_actions=3, input_size=36)


@pytest.fixture
def modules(a3c):
    a3c.network.zero_grad(set_to_none=True)
    return a3c


def a3c_batch(num_actions=3, input_size=36) -> TensorDict:
    gen = torch.Generator().manual_seed(0)
    pixels = torch.randint(0, 256, (2, 4, 4, input_size, input_size), generator=gen)
    next_pixels = torch.randint(0, 256, (2, 4, 4, input_size, input_size), generator=gen)
    done = torch.zeros(2, 4, 1, dtype=torch.bool)
    done[0, 1] = True
    return TensorDict(
        {
            "pixels": pixels.to(torch.uint8),
            # what a collector leaves behind: features without gradient, to be ignored
            "hidden": torch.zeros(2, 4, 512),
            "action": torch.randint(0, num_actions, (2, 4), generator=gen),
            ("next", "pixels"): next_pixels.to(torch.uint8),
            ("next", "reward"): torch.randn(2, 4, 1, generator=gen) * 5,
            ("next", "done"): done,
            ("next", "terminated"): done.clone(),
        },
        [2, 4],
    )


def grads(network) -> dict[str, torch.Tensor | None]:
    return {
        name: None if p.grad is None else p.grad.clone() for name, p in network.named_parameters()
    }


def test_gradients_reach_trunk_and_heads_once(modules):
    loss = TBA3CLoss(modules.actor, modules.critic)
    loss.make_value_estimator(value_transform=paper_value_transform())
    assert {id(p) for p in loss.parameters()} == {id(p) for p in modules.network.parameters()}
    data = a3c_batch()
    out = loss(data)
    (out["loss_objective"] + out["loss_entropy"] + out["loss_critic"]).backward()
    got = grads(modules.network)
    assert all(g is not None and g.abs().sum() > 0 for g in got.values()), got.keys()

    # the same loss written on the bare network: equal gradients mean the trunk
    # ran once on fresh features (not the stored "hidden") and nothing is doubled
    modules.network.zero_grad()
    logits, value = modules.network(data["pixels"])
    target = data["value_target"]
    log_p = torch.log_softmax(logits, -1)
    chosen = log_p.gather(-1, data["action"][..., None])
    entropy = -(log_p.exp() * log_p).sum(-1)
    error = target - value
    reference = (
        -(chosen * error.detach()).mean() - 0.01 * entropy.mean() + 0.5 * (0.5 * error**2).mean()
    )
    reference.backward()
    for name, expected in grads(modules.network).items():
        torch.testing.assert_close(got[name], expected, rtol=1e-4, atol=1e-6, msg=name)


def test_bootstrap_uses_next_state_features(modules):
    loss = TBA3CLoss(modules.actor, modules.critic)
    loss.make_value_estimator(value_transform=paper_value_transform())
    data = a3c_batch()
    loss(data)
    with torch.no_grad():
        _, v_next = modules.network(data["next", "pixels"][1, -1])
    # row 1 has no terminal: its last target is h(r + gamma h^-1(V(s_T)))
    expected = h(data["next", "reward"][1, -1] + 0.99 * h_inv(v_next))
    torch.testing.assert_close(data["value_target"][1, -1], expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(
    "term, silent, active",
    [("loss_objective", "fc3", "fc2"), ("loss_critic", "fc2", "fc3")],
)
def test_each_term_trains_only_its_head(modules, term, silent, active):
    loss = TBA3CLoss(modules.actor, modules.critic)
    loss(a3c_batch())[term].backward()
    for layer in (active, "conv1", "fc1"):
        weight = modules.network.layer(layer).weight
        assert weight.grad is not None and weight.grad.abs().sum() > 0, layer
    silent_grad = modules.network.layer(silent).weight.grad
    assert silent_grad is None or torch.count_nonzero(silent_grad) == 0


def test_set_keys_renames_every_entry():
    from torchrl.modules import ValueOperator

    actor, critic = tabular_modules()
    reference = TBA3CLoss(actor, critic).make_value_estimator(gamma=GAMMA)(
        batch([(0, 1)], [(1, 0)])
    )
    renamed_critic = ValueOperator(critic.module, in_keys=["observation"], out_keys=["v"])
    loss = TBA3CLoss(actor, renamed_critic)
    # as in TorchRL, keys first: the estimator checks that the critic writes its value key
    loss.set_keys(value="v", value_target="R", action="a", reward="r", done="d")
    loss.make_value_estimator(gamma=GAMMA)
    loss.set_keys(terminated="term")  # forwarded to the estimator made before
    data = batch([(0, 1)], [(1, 0)])
    data.rename_key_("action", "a")
    for old, new in (("reward", "r"), ("done", "d"), ("terminated", "term")):
        data.rename_key_(("next", old), ("next", new))
    out = loss(data)
    assert "R" in data.keys() and "value_target" not in data.keys()
    for name in reference.keys():
        assert out[name].item() == pytest.approx(reference[name].item()), name
    assert ("next", "r") in loss.in_keys and "a" in loss.in_keys


def test_bad_input_names_the_key():
    actor, critic = tabular_modules()
    loss = TBA3CLoss(actor, critic)
    data = batch()
    del data["next", "reward"]
    with pytest.raises(KeyError, match="reward"):
        loss(data)
    with pytest.raises(ValueError, match="time dimension"):
        loss(batch()[0, 0])
    bad = batch()
    bad["next", "reward"] = torch.zeros(2, 3, 1)[..., 0]
    with pytest.raises(ValueError, match=r"\(2, 3, 1\)"):
        loss(bad)
    with pytest.raises(ValueError, match="gamma"):
        loss.make_value_estimator(gamma=1.5)


def cartpole(onehot: bool):
    """CartPole with a small MLP actor and critic, plain TorchRL modules."""
    from torchrl.envs import GymEnv, StepCounter, TransformedEnv
    from torchrl.modules import MLP, OneHotCategorical, ProbabilisticActor, ValueOperator

    torch.manual_seed(0)
    env = TransformedEnv(
        GymEnv("CartPole-v1", categorical_action_encoding=not onehot), StepCounter()
    )
    env.set_seed(0)
    actor = ProbabilisticActor(
        TensorDictModule(
            MLP(in_features=4, out_features=2, num_cells=[64]),
            in_keys=["observation"],
            out_keys=["logits"],
        ),
        in_keys=["logits"],
        spec=env.action_spec,
        distribution_class=OneHotCategorical if onehot else Categorical,
    )
    critic = ValueOperator(MLP(in_features=4, out_features=1, num_cells=[64]), ["observation"])
    return env, actor, critic


def train(env, actor, critic, frames: int, frames_per_batch: int = 50) -> list[list[int]]:
    """A2C-style synchronous training with TBA3CLoss; the lengths of the
    episodes that ended in each batch."""
    from torchrl.collectors import Collector

    torch.set_num_threads(1)
    loss = TBA3CLoss(actor, critic).make_value_estimator(gamma=0.99)
    optim = torch.optim.Adam(loss.parameters(), lr=1e-2)
    collector = Collector(
        env,
        actor,
        frames_per_batch=frames_per_batch,
        total_frames=frames,
        auto_register_policy_transforms=False,
    )
    lengths = []
    for data in collector:
        assert data.batch_size == (frames_per_batch,)
        out = loss(data)
        assert set(out.keys()) == set(loss.out_keys)
        assert all(math.isfinite(v.item()) for v in out.values()), out.to_dict()
        optim.zero_grad()
        (out["loss_objective"] + out["loss_entropy"] + out["loss_critic"]).backward()
        optim.step()
        done = data["next", "done"].squeeze(-1)
        lengths.append(data["next", "step_count"].squeeze(-1)[done].tolist())
    collector.shutdown()
    return lengths


def test_one_hot_actions_from_a_collector():
    lengths = train(*cartpole(onehot=True), frames=300)
    assert len(lengths) == 6 and sum(map(len, lengths)) > 0


def test_generic_torchrl_modules_learn_cartpole():
    lengths = train(*cartpole(onehot=False), frames=6000)
    first = [n for batch_lengths in lengths[:20] for n in batch_lengths]
    last = [n for batch_lengths in lengths[-20:] for n in batch_lengths]
    first_mean, last_mean = sum(first) / len(first), sum(last) / len(last)
    print(
        f"CartPole mean episode length: first 1000 frames {first_mean:.1f}, "
        f"last 1000 frames {last_mean:.1f}"
    )
    assert last_mean > 2 * first_mean
