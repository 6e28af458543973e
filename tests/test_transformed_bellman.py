"""TransformedBellmanEstimator against NumPy, in TorchRL's own A2C and PPO losses, and as
TBA3CLoss's value estimator (with TorchRL's estimators as alternatives)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tabular import tabular_actor_critic
from tensordict import TensorDict
from torchrl.modules import SignedHyperbolicValueTransform
from torchrl.objectives import A2CLoss, ClipPPOLoss, ValueEstimators
from torchrl.objectives.value import TD1Estimator

from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives import TBA3CLoss, TransformedBellmanEstimator, state_value_network

GAMMA = 0.95
STATES, ACTIONS = 6, 3
gen = torch.Generator().manual_seed(0)
LOGITS = torch.randn(STATES, ACTIONS, generator=gen)
VALUES = torch.randn(STATES, generator=gen) * 3
B, T = 3, 6
OBS = torch.randint(STATES, (B, T), generator=gen)
NEXT_OBS = torch.randint(STATES, (B, T), generator=gen)
ACTION = torch.randint(ACTIONS, (B, T), generator=gen)
REWARD = torch.randn(B, T, generator=gen) * 10
# (row, t): a terminal and a truncation inside row 0, a truncation at the last step of
# row 1, a terminal at the last step of row 2
TERMINATED = [(0, 1), (2, 5)]
TRUNCATED = [(0, 3), (1, 5)]


def np_h(z: np.ndarray, eps: float) -> np.ndarray:
    return np.sign(z) * (np.sqrt(np.abs(z) + 1) - 1) + eps * z


def np_h_inv(x: np.ndarray, eps: float) -> np.ndarray:
    return np.sign(x) * (((np.sqrt(1 + 4 * eps * (np.abs(x) + 1 + eps)) - 1) / (2 * eps)) ** 2 - 1)


def numpy_targets(terminated, truncated, eps: float | None) -> np.ndarray:
    """R_t = h(r_t + gamma h^-1(R_{t+1})), R_T = V(s_T); 0 after a terminal, V(s_{t+1})
    after a truncation; h the identity when ``eps`` is None."""
    h = (lambda z: z) if eps is None else (lambda z: np_h(z, eps))
    h_inv = (lambda x: x) if eps is None else (lambda x: np_h_inv(x, eps))
    reward, values = REWARD.double().numpy(), VALUES.double().numpy()
    next_value = values[NEXT_OBS.numpy()]
    targets = np.zeros((B, T))
    for row in range(B):
        for t in reversed(range(T)):
            if (row, t) in terminated:
                future = 0.0
            elif (row, t) in truncated or t == T - 1:
                future = next_value[row, t]
            else:
                future = targets[row, t + 1]
            targets[row, t] = h(reward[row, t] + GAMMA * h_inv(future))
    return targets


def segment(terminated=TERMINATED, truncated=TRUNCATED) -> TensorDict:
    term = torch.zeros(B, T, 1, dtype=torch.bool)
    trunc = torch.zeros(B, T, 1, dtype=torch.bool)
    for row, t in terminated:
        term[row, t] = True
    for row, t in truncated:
        trunc[row, t] = True
    eye = torch.eye(STATES)
    return TensorDict(
        {
            "observation": eye[OBS],
            "action": ACTION,
            ("next", "observation"): eye[NEXT_OBS],
            ("next", "reward"): REWARD[..., None],
            ("next", "done"): term | trunc,
            ("next", "terminated"): term,
            ("next", "truncated"): trunc,
        },
        [B, T],
    )


TRANSFORMS = {
    "identity": (None, None),
    "paper h": (paper_value_transform(), 1e-2),
    "torchrl h": (SignedHyperbolicValueTransform(epsilon=1e-3), 1e-3),
}


@pytest.mark.parametrize("transform", list(TRANSFORMS))
def test_targets_and_advantage_match_numpy(transform):
    value_transform, eps = TRANSFORMS[transform]
    _, critic = tabular_actor_critic(LOGITS, VALUES)
    estimator = TransformedBellmanEstimator(
        gamma=GAMMA, value_network=critic, value_transform=value_transform
    )
    data = estimator(segment())
    expected = numpy_targets(TERMINATED, TRUNCATED, eps)
    np.testing.assert_allclose(data["value_target"].squeeze(-1).numpy(), expected, rtol=1e-5)
    value = VALUES[OBS].double().numpy()
    np.testing.assert_allclose(data["state_value"].squeeze(-1).numpy(), value, rtol=1e-6)
    np.testing.assert_allclose(data["advantage"].squeeze(-1).numpy(), expected - value, rtol=1e-5)
    assert not data["advantage"].requires_grad and not data["value_target"].requires_grad
    # the identity and h differ on these rewards, so the h cases test something
    if eps is not None:
        assert np.abs(expected - numpy_targets(TERMINATED, TRUNCATED, None)).max() > 1.0


def test_next_state_values_only_at_the_last_step_and_truncations():
    _, critic = tabular_actor_critic(LOGITS, VALUES)
    seen = []
    critic.module.register_forward_hook(lambda m, args, out: seen.append(tuple(args[0].shape)))
    estimator = TransformedBellmanEstimator(gamma=GAMMA, value_network=critic)
    estimator.value_estimate(segment())
    # rows 0 and 1 bootstrap at their last step, row 0 also at its truncation (0, 3), the
    # truncation at (1, 5) is row 1's last step, row 2 ends on a terminal: 3 next states
    assert seen == [(3, STATES)]
    estimator(segment())
    assert seen[1:] == [(3, STATES), (B, T, STATES)]  # then V(s_t) for the advantage


def test_given_next_values_and_values_from_the_input():
    expected = numpy_targets(TERMINATED, TRUNCATED, 1e-2)
    data = segment()
    data["state_value"] = VALUES[OBS][..., None]
    data["next", "state_value"] = VALUES[NEXT_OBS][..., None]
    estimator = TransformedBellmanEstimator(
        gamma=GAMMA, value_network=None, value_transform=paper_value_transform()
    )
    assert estimator.in_keys == [
        "state_value",
        ("next", "reward"),
        ("next", "done"),
        ("next", "terminated"),
        ("next", "state_value"),
    ]
    estimator(data)
    np.testing.assert_allclose(data["value_target"].squeeze(-1).numpy(), expected, rtol=1e-5)
    _, critic = tabular_actor_critic(LOGITS, VALUES)
    with_network = TransformedBellmanEstimator(
        gamma=GAMMA, value_network=critic, value_transform=paper_value_transform()
    )
    targets = with_network.value_estimate(segment(), next_value=data["next", "state_value"])
    torch.testing.assert_close(targets, data["value_target"])


def test_functional_params_are_used():
    _, critic = tabular_actor_critic(LOGITS, VALUES)
    estimator = TransformedBellmanEstimator(gamma=GAMMA, value_network=critic)
    params = TensorDict.from_module(critic).detach().clone()
    params.apply_(lambda p: p.mul_(0.0))  # a critic whose values are all 0
    data = estimator(segment(), params=params)
    assert (data["state_value"] == 0).all()
    # no bootstrap anywhere: plain discounted rewards to the row's end or terminal
    reward = REWARD.numpy()
    assert data["value_target"][2, 5].item() == pytest.approx(reward[2, 5])
    assert data["value_target"][1, 4].item() == pytest.approx(reward[1, 4] + GAMMA * reward[1, 5])
    # the module's own parameters are untouched
    assert critic.module.weight.abs().sum() > 0


def test_keys_and_errors():
    _, critic = tabular_actor_critic(LOGITS, VALUES)
    estimator = TransformedBellmanEstimator(gamma=GAMMA, value_network=critic)
    estimator.set_keys(reward="r", advantage="adv", value_target="R")
    data = segment().rename_key_(("next", "reward"), ("next", "r"))
    estimator(data)
    assert {"adv", "R"} <= set(data.keys())
    np.testing.assert_allclose(
        data["R"].squeeze(-1).numpy(), numpy_targets(TERMINATED, TRUNCATED, None), rtol=1e-5
    )
    assert ("next", "r") in estimator.in_keys and ("next", "observation") in estimator.in_keys
    with pytest.raises(KeyError, match=r"TransformedBellmanEstimator: .*no entry \('next', 'r'\)"):
        estimator(segment())
    bad = segment().rename_key_(("next", "reward"), ("next", "r"))
    bad["next", "done"] = bad["next", "done"].squeeze(-1)
    with pytest.raises(ValueError, match=r"\('next', 'done'\) must be shaped \(3, 6, 1\)"):
        estimator(bad)
    with pytest.raises(ValueError, match="needs a time dimension"):
        estimator(segment()[0, 0])
    no_next_obs = segment().rename_key_(("next", "reward"), ("next", "r"))
    del no_next_obs["next", "observation"]
    with pytest.raises(KeyError, match="read by the value network on next states"):
        estimator(no_next_obs)
    with pytest.raises(ValueError, match=r"gamma must be in \[0, 1\]"):
        TransformedBellmanEstimator(gamma=1.01, value_network=critic)


def test_state_value_network_runs_the_shared_trunk_first():
    torch.manual_seed(0)
    modules = make_a3c_modules(num_actions=3, input_size=36)
    value_network = state_value_network(modules.actor, modules.critic)
    assert value_network.in_keys == ["pixels"] and value_network.out_keys == ["state_value"]
    pixels = torch.randint(0, 256, (2, 4, 36, 36), dtype=torch.uint8)
    with torch.no_grad():
        value = value_network(TensorDict({"pixels": pixels}, [2]))["state_value"]
        torch.testing.assert_close(value, modules.network(pixels)[1])
    _, critic = tabular_actor_critic(LOGITS, VALUES)
    actor, _ = tabular_actor_critic(LOGITS, VALUES)
    assert state_value_network(actor, critic) is critic  # a critic on the observation


def tabular_log_prob() -> torch.Tensor:
    return torch.log_softmax(LOGITS[OBS], -1).gather(-1, ACTION[..., None]).squeeze(-1)


@pytest.mark.parametrize("loss_class", [A2CLoss, ClipPPOLoss])
def test_torchrl_losses_train_on_h_targets(loss_class):
    actor, critic = tabular_actor_critic(LOGITS, VALUES)
    loss = loss_class(actor, critic, entropy_bonus=False, loss_critic_type="l2")
    loss.make_value_estimator(
        TransformedBellmanEstimator,
        gamma=GAMMA,
        value_network=critic,
        value_transform=paper_value_transform(),
    )
    assert isinstance(loss.value_estimator, TransformedBellmanEstimator)
    data = segment()
    # the behaviour policy is the current one: PPO's ratio is 1, its objective -A
    data[loss.tensor_keys.sample_log_prob] = tabular_log_prob()
    out = loss(data)
    target = numpy_targets(TERMINATED, TRUNCATED, 1e-2)
    advantage = target - VALUES[OBS].double().numpy()
    if loss_class is A2CLoss:
        objective = -(tabular_log_prob().double().numpy() * advantage).mean()
    else:
        objective = -advantage.mean()
    assert out["loss_objective"].item() == pytest.approx(objective, rel=1e-5)
    assert out["loss_critic"].item() == pytest.approx((advantage**2).mean(), rel=1e-5)
    sum(v for k, v in out.items() if k.startswith("loss_")).backward()
    assert critic.module.weight.grad.abs().sum() > 0


# -- TBA3CLoss.make_value_estimator ---------------------------------------------------


def test_tba3c_default_estimator_is_made_on_first_use():
    actor, critic = tabular_actor_critic(LOGITS, VALUES)
    loss = TBA3CLoss(actor, critic)
    assert loss._value_estimator is None
    loss(segment())
    estimator = loss.value_estimator
    assert type(estimator) is TransformedBellmanEstimator
    assert estimator.gamma.item() == pytest.approx(0.99) and estimator.value_transform is None
    assert {id(p) for p in loss.parameters()} == {
        id(p) for p in (*actor.parameters(), *critic.parameters())
    }


@pytest.mark.parametrize("truncated", [[], TRUNCATED], ids=["terminals only", "with truncations"])
def test_tba3c_with_torchrl_td1_gives_the_plain_targets(truncated):
    actor, critic = tabular_actor_critic(LOGITS, VALUES)
    ours = TBA3CLoss(actor, critic).make_value_estimator(gamma=GAMMA)
    td1 = TBA3CLoss(actor, critic).make_value_estimator(ValueEstimators.TD1, gamma=GAMMA)
    assert type(td1.value_estimator) is TD1Estimator
    data_ours, data_td1 = segment(truncated=truncated), segment(truncated=truncated)
    out_ours, out_td1 = ours(data_ours), td1(data_td1)
    torch.testing.assert_close(data_td1["value_target"], data_ours["value_target"])
    for key in out_ours.keys():
        torch.testing.assert_close(out_td1[key], out_ours[key])


def test_tba3c_accepts_a_class_an_instance_and_td_estimators():
    actor, critic = tabular_actor_critic(LOGITS, VALUES)
    expected = torch.tensor(numpy_targets(TERMINATED, TRUNCATED, 1e-2), dtype=torch.float32)
    h = paper_value_transform()
    by_class = TBA3CLoss(actor, critic).make_value_estimator(
        TransformedBellmanEstimator, gamma=GAMMA, value_transform=h
    )
    instance = TransformedBellmanEstimator(gamma=GAMMA, value_network=critic, value_transform=h)
    by_instance = TBA3CLoss(actor, critic).make_value_estimator(instance)
    assert by_instance.value_estimator is instance
    for loss in (by_class, by_instance):
        data = segment()
        loss(data)
        torch.testing.assert_close(data["value_target"].squeeze(-1), expected)
    for value_type in (ValueEstimators.TD0, ValueEstimators.TDLambda):
        loss = TBA3CLoss(actor, critic).make_value_estimator(value_type, gamma=GAMMA)
        data = segment()
        out = loss(data)
        assert data["value_target"].shape == (B, T, 1) and torch.isfinite(out["loss_critic"])


def test_tba3c_estimator_errors():
    actor, critic = tabular_actor_critic(LOGITS, VALUES)
    with pytest.raises(TypeError, match=r"make_value_estimator\(gamma=..., value_transform=...\)"):
        TBA3CLoss(actor, critic, gamma=0.99)
    with pytest.raises(TypeError, match="belong to the value estimator"):
        TBA3CLoss(actor, critic, value_transform=paper_value_transform())
    loss = TBA3CLoss(actor, critic)
    with pytest.raises(NotImplementedError, match="Supported value types"):
        loss.make_value_estimator(ValueEstimators.GAE)
    instance = TransformedBellmanEstimator(gamma=GAMMA, value_network=critic)
    with pytest.raises(ValueError, match=r"takes no hyperparameters, got \['gamma'\]"):
        loss.make_value_estimator(instance, gamma=0.5)
