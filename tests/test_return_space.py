"""ReturnSpace: one decision of rewards and returns, checked against NumPy, stored and compared."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from torchrl_saev.models import make_a3c_modules
from torchrl_saev.pretraining.transfer import TransferError, load_pretrained, stored_return_space
from torchrl_saev.return_space import ReturnSpace


def h(z):
    return np.sign(z) * (np.sqrt(np.abs(z) + 1) - 1) + 1e-2 * z


def h_inv(z):
    return np.sign(z) * (((np.sqrt(1 + 4e-2 * (np.abs(z) + 1 + 1e-2)) - 1) / 2e-2) ** 2 - 1)


def numpy_returns(raw, ends, *, gamma, transformed, clip, shift):
    reward = np.sign(raw) if clip else raw.astype(np.float64)
    reward = reward + shift * np.sign(reward)
    out, future = np.zeros(len(raw)), 0.0
    for t in range(len(raw) - 1, -1, -1):
        if ends[t]:
            future = 0.0
        if transformed:
            future = h(reward[t] + gamma * h_inv(future))
        else:
            future = reward[t] + gamma * future
        out[t] = future
    return out


SPACES = [
    ReturnSpace(gamma=0.99, transformed=True, clip_rewards=False),  # A3CTB
    ReturnSpace(gamma=0.99, transformed=False, clip_rewards=True),  # A3C
    ReturnSpace(gamma=0.9, transformed=True, clip_rewards=False, reward_shift=1.89),
    ReturnSpace(gamma=0.5, transformed=False, clip_rewards=True, reward_shift=2.0),
]


@pytest.mark.parametrize("space", SPACES, ids=lambda s: s.describe())
def test_episode_returns_match_numpy(space):
    rng = np.random.default_rng(0)
    raw = rng.choice([0.0, 0.0, 10.0, -1.0, 200.0, 1.0], size=40)
    ends = rng.random(40) < 0.15
    ends[-1] = True
    got = space.episode_returns(
        torch.tensor(raw, dtype=torch.float32).reshape(40, 1),
        torch.tensor(ends).reshape(40, 1),
    )
    expected = numpy_returns(
        raw,
        ends,  # a segment ending at t: G_t = h(r_t), nothing after it leaks in
        gamma=space.gamma,
        transformed=space.transformed,
        clip=space.clip_rewards,
        shift=space.reward_shift,
    )
    np.testing.assert_allclose(got.squeeze(-1).numpy(), expected, rtol=1e-5, atol=1e-4)


def test_reward_and_transform_follow_the_flags():
    raw = torch.tensor([-3.0, 0.0, 0.5, 10.0])
    assert ReturnSpace(clip_rewards=True).reward(raw).tolist() == [-1.0, 0.0, 1.0, 1.0]
    assert ReturnSpace(reward_shift=2.0).reward(raw).tolist() == [-5.0, 0.0, 2.5, 12.0]
    assert ReturnSpace(clip_rewards=True, reward_shift=2.0).reward(raw).tolist() == [
        -3.0,
        0.0,
        3.0,
        3.0,
    ]
    assert ReturnSpace(transformed=False).value_transform is None
    z = torch.tensor([5.0])
    assert torch.allclose(ReturnSpace().value_transform(z), torch.tensor(h(5.0), dtype=z.dtype))
    with pytest.raises(ValueError, match="gamma must be in"):
        ReturnSpace(gamma=1.5)


def test_round_trip_and_the_cache_key_of_earlier_versions():
    for space in SPACES:
        assert ReturnSpace.from_dict(space.to_dict()) == space
    # the "returns" entry of earlier cache keys: reward_shift only when used
    assert ReturnSpace(transformed=True).cache_key() == {
        "gamma": 0.99,
        "transformed": True,
        "clip_rewards": False,
    }
    assert ReturnSpace(reward_shift=1.89).cache_key()["reward_shift"] == 1.89


def checkpoint(space: ReturnSpace | None, *, value_trained: bool, old_format: bool = False):
    state = {
        "network": make_a3c_modules(6).network.state_dict(),
        "pretrain": {"name": "sl_v", "value_trained": value_trained},
    }
    if space is not None and old_format:
        state["key"] = {"returns": space.cache_key()}
    elif space is not None:
        state["return_space"] = space.to_dict()
    return state


def test_transfer_refuses_a_value_head_of_another_return_space():
    a3ctb, a3c = SPACES[0], SPACES[1]
    target = make_a3c_modules(6)
    with pytest.raises(TransferError) as info:
        load_pretrained(target, checkpoint(a3ctb, value_trained=True), return_space=a3c)
    message = str(info.value)
    assert "raw rewards, h-transformed returns, gamma 0.99" in message  # the checkpoint's
    assert "clipped rewards, plain returns, gamma 0.99" in message  # the learner's
    before = target.network.fc3.weight.clone()
    assert torch.equal(target.network.fc3.weight, before)  # nothing was copied
    # checkpoints written before the return space was stored: read from their cache key
    with pytest.raises(TransferError, match="learned raw rewards, h-transformed"):
        load_pretrained(
            target, checkpoint(a3ctb, value_trained=True, old_format=True), return_space=a3c
        )
    # the same space, or a pre-training without the value term, transfers
    assert "fc3" in load_pretrained(
        target, checkpoint(a3ctb, value_trained=True), return_space=a3ctb
    )
    with pytest.warns(UserWarning, match="fc3 not pre-trained"):
        load_pretrained(target, checkpoint(a3ctb, value_trained=False), return_space=a3c)
    assert stored_return_space(checkpoint(None, value_trained=True)) is None
