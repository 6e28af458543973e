"""The Atari env: frames as the demonstrations, episodic life, whole-game scores, vector env."""

from __future__ import annotations

import cv2
import gymnasium as gym
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.collectors import Collector
from torchrl.data import Categorical
from torchrl.envs.utils import check_env_specs

from torchrl_saev.envs import (
    UnknownGameError,
    make_atari_env,
    make_vector_atari_env,
    minimal_action_set,
)
from torchrl_saev.envs.atari import FIRE, NOOP, make_gym_atari_env
from torchrl_saev.envs.games import gym_id

torch.set_num_threads(1)

MSPACMAN_UPRIGHT = 5  # index of UPRIGHT in MsPacman's minimal action set: loses lives fast


def _ale(env):
    return env._env.unwrapped.ale


def _constant_policy(action: int):
    def policy(td: TensorDict) -> TensorDict:
        return td.set("action", torch.full(td.batch_size, action, dtype=torch.int64))

    return policy


def _independent_observation(rgb3: np.ndarray, rgb4: np.ndarray, input_size: int) -> np.ndarray:
    grey = cv2.cvtColor(np.maximum(rgb3, rgb4), cv2.COLOR_RGB2GRAY)
    frame = cv2.resize(grey, (84, 84), interpolation=cv2.INTER_AREA)
    return cv2.resize(frame, (input_size, input_size), interpolation=cv2.INTER_AREA)


@pytest.mark.parametrize("input_size", [88, 84])
def test_pixels_shape_dtype_and_specs(input_size):
    env = make_atari_env("Pong", input_size=input_size, seed=0)
    check_env_specs(env)
    td = env.rollout(3)
    assert td["pixels"].shape == (3, 4, input_size, input_size)
    assert td["pixels"].dtype == torch.uint8
    assert isinstance(env.action_spec, Categorical)
    assert env.action_spec.n == len(minimal_action_set("Pong")) == 6
    assert td["action"].dtype == torch.int64
    assert td["next", "episode_score"].dtype == torch.float32
    assert td["next", "game_over"].dtype == torch.bool
    assert td["next", "lives"].dtype == torch.int64
    assert td["next", "reward"].shape == td["next", "game_over"].shape == (3, 1)


def test_frame_stack_option():
    env = make_atari_env("Pong", frame_stack=2, input_size=84, seed=0)
    assert env.reset()["pixels"].shape == (2, 84, 84)


def test_frames_match_an_independent_computation_on_raw_ale_frames():
    env = make_atari_env("Pong", seed=1)
    td = env.reset()
    # the reset stack is the first frame repeated
    for k in range(1, 4):
        assert torch.equal(td["pixels"][k], td["pixels"][0])
    plain = gym.make(gym_id("Pong"), frameskip=1, repeat_action_probability=0.0)
    plain.reset(seed=1)
    plain.unwrapped.ale.restoreState(_ale(env).cloneState())
    rng = np.random.default_rng(0)
    max_differs_from_last = False
    for _ in range(120):
        action = int(rng.integers(6))
        td["action"] = torch.tensor(action)
        td = env.step(td)
        frames, reward = [], 0.0
        for _ in range(4):
            rgb, r, *_ = plain.step(action)
            frames.append(rgb)
            reward += r
        expected = _independent_observation(frames[2], frames[3], 88)
        nxt = td["next"]
        np.testing.assert_array_equal(nxt["pixels"][-1].numpy(), expected)
        # the stack shifts by one frame per step
        assert torch.equal(nxt["pixels"][:-1], td["pixels"][1:])
        assert nxt["reward"].item() == reward
        last_only = _independent_observation(frames[3], frames[3], 88)
        max_differs_from_last |= not np.array_equal(expected, last_only)
        td = env.step_mdp(td)
    assert max_differs_from_last  # the max over two frames was exercised


def test_seed_fixes_noops_and_rollouts():
    def first_frames(seed):
        env = make_atari_env("Pong", seed=seed)
        frame_number = _ale(env).getEpisodeFrameNumber()
        return frame_number, env.rollout(20, _constant_policy(2))["next", "pixels"]

    n0, pixels0 = first_frames(0)
    n0_again, pixels0_again = first_frames(0)
    n1, _ = first_frames(1)
    # noops, then a 4-frame FIRE step and a 4-frame RIGHT step; seed 0 draws 26 noops, seed 1 15
    assert (n0, n1) == (26 + 8, 15 + 8)
    assert n0 == n0_again
    assert torch.equal(pixels0, pixels0_again)


class RecordingALE:
    """The env's ALE, recording the ALE action of every frame it plays."""

    def __init__(self, ale):
        self.ale = ale
        self.actions: list[int] = []

    def act(self, action: int) -> float:
        self.actions.append(int(action))
        return self.ale.act(action)

    def __getattr__(self, name: str):
        return getattr(self.ale, name)


def _recorded_reset(env) -> list[int]:
    ale = env._ale = RecordingALE(env._ale)
    env.reset()
    env._ale = ale.ale
    return ale.actions


def _reset_steps(game: str) -> list[int]:
    """ALE actions after the no-ops: the authors' FireResetEnv presses env actions 1
    (FIRE) and 2 (RIGHT, ALE id 3, in Pong and Breakout), 4 frames each."""
    actions = minimal_action_set(game)
    return [FIRE] * 4 + [actions[2]] * 4 if actions[1] == FIRE else []


@pytest.mark.parametrize(
    ("game", "fires"), [("Pong", True), ("Breakout", True), ("MsPacman", False)]
)
def test_a_new_game_fires_then_plays_action_2_as_the_authors_fire_reset(game, fires):
    env = make_gym_atari_env(game, noop_max=5)
    env.reset(seed=0)
    fire = _reset_steps(game)
    assert bool(fire) == fires and (not fires or fire[-1] == 3)
    played = _recorded_reset(env)
    noops = len(played) - len(fire)
    assert 1 <= noops <= 5 and played == [NOOP] * noops + fire


@pytest.mark.parametrize("game", ["Breakout", "MsPacman"])
def test_a_lost_life_plays_a_noop_step_then_the_fire_reset(game):
    env = make_gym_atari_env(game, noop_max=5)
    env.reset(seed=0)
    for _ in range(2000):  # standing still loses a life
        *_, terminated, _, info = env.step(0)
        if terminated:
            break
    assert terminated and not info["game_over"][0]
    # the authors' EpisodicLifeEnv plays one no-op step, their FireResetEnv wraps it
    assert _recorded_reset(env) == [NOOP] * 4 + _reset_steps(game)


def test_life_loss_is_terminal_but_the_game_goes_on():
    env = make_atari_env("MsPacman", seed=0)
    td = env.rollout(600, _constant_policy(MSPACMAN_UPRIGHT), break_when_any_done=False)
    nxt = td["next"]
    terminated = nxt["terminated"].squeeze(-1)
    game_over = nxt["game_over"].squeeze(-1)
    ends = terminated.nonzero().squeeze(-1).tolist()
    assert len(ends) >= 3
    first_game = [t for t in ends if t <= game_over.nonzero()[0].item()]
    assert len(first_game) == 3  # MsPacman: three lives, the last ends the game
    assert game_over[first_game].tolist() == [False, False, True]
    assert torch.equal(nxt["done"], nxt["terminated"])
    assert not nxt["truncated"].any()
    lives = td["lives"].squeeze(-1)
    assert lives[0].item() == 3
    for t in first_game[:2]:
        assert nxt["lives"][t].item() == lives[t].item() - 1
        # the reset after a life loss continues the same game
        assert td["lives"][t + 1].item() == nxt["lives"][t].item()
        assert td["episode_score"][t + 1].item() == nxt["episode_score"][t].item()
        # ... with a fresh stack of one frame
        assert all(torch.equal(td["pixels"][t + 1][k], td["pixels"][t + 1][0]) for k in range(4))
    end = first_game[2]
    score = nxt["episode_score"][end].item()
    assert score == nxt["reward"][: end + 1].sum().item()
    assert score > 0
    # a real reset after game over
    assert td["episode_score"][end + 1].item() == 0.0
    assert td["lives"][end + 1].item() == 3


def test_without_episodic_life_only_game_over_terminates():
    env = make_atari_env("MsPacman", episodic_life=False, seed=0)
    td = env.rollout(600, _constant_policy(MSPACMAN_UPRIGHT))  # stops at the first done
    nxt = td["next"]
    assert nxt["terminated"].squeeze(-1).tolist() == [False] * (len(td) - 1) + [True]
    assert nxt["game_over"][-1].item()
    assert td["lives"][0].item() == 3 and nxt["lives"][-1].item() == 0
    assert nxt["episode_score"][-1].item() == nxt["reward"].sum().item()


def test_clip_rewards_gives_sign_and_raw_episode_score():
    policy = _constant_policy(MSPACMAN_UPRIGHT)
    raw = make_atari_env("MsPacman", seed=3).rollout(150, policy)
    clipped = make_atari_env("MsPacman", seed=3, clip_rewards=True).rollout(150, policy)
    raw_reward = raw["next", "reward"]
    assert raw_reward.max().item() == 10.0  # MsPacman dots are worth 10
    assert torch.equal(clipped["next", "reward"], raw_reward.sign())
    assert torch.equal(clipped["next", "episode_score"], raw["next", "episode_score"])
    assert clipped["next", "episode_score"][-1].item() == raw_reward.sum().item()


def test_unknown_game_lists_close_names():
    with pytest.raises(UnknownGameError, match="Pong"):
        make_atari_env("Pongg")
    with pytest.raises(UnknownGameError, match="MsPacman"):
        make_vector_atari_env("MsPacmen", 2)


def test_game_name_forms():
    for name in ("Pong", "ALE/Pong-v5", "PongNoFrameskip-v4"):
        assert make_atari_env(name, seed=0).action_spec.n == 6


def test_bad_arguments_name_the_value():
    with pytest.raises(ValueError, match="input_size must be a positive integer, got 0"):
        make_atari_env("Pong", input_size=0)
    with pytest.raises(ValueError, match="num_envs must be a positive integer, got 0"):
        make_vector_atari_env("Pong", 0)
    env = make_atari_env("Pong", seed=0)
    td = env.reset().set("action", torch.tensor(6))
    with pytest.raises(ValueError, match="action 6 is outside the minimal action set of size 6"):
        env.step(td)


def test_vector_env_seeds_and_batch_shape():
    check_env_specs(make_vector_atari_env("Pong", 3, seed=10, input_size=84))
    # a fresh one: check_env_specs' resets draw no-op counts, and how far the reset's
    # RIGHT step moves Pong's paddle depends on the no-ops before it
    vector = make_vector_atari_env("Pong", 3, seed=10, input_size=84)
    assert vector.batch_size == (3,)
    td = vector.rollout(5, _constant_policy(0))
    assert td["pixels"].shape == (3, 5, 4, 84, 84)
    assert td["next", "episode_score"].shape == (3, 5, 1)
    for i in range(3):
        single = make_atari_env("Pong", seed=10 + i, input_size=84)
        expected = single.rollout(5, _constant_policy(0))["pixels"]
        assert torch.equal(td["pixels"][i], expected)


def test_vector_env_partial_resets_in_a_collector():
    env = make_vector_atari_env("MsPacman", 2, seed=0)
    policy = TensorDictModule(
        lambda pixels: torch.full(pixels.shape[:-3], MSPACMAN_UPRIGHT, dtype=torch.int64),
        in_keys=["pixels"],
        out_keys=["action"],
    )
    collector = Collector(
        env,
        policy,
        frames_per_batch=2 * 420,
        total_frames=2 * 420,
        auto_register_policy_transforms=False,
    )
    batch = next(iter(collector))
    collector.shutdown()
    assert batch.batch_size == (2, 420)
    nxt = batch["next"]
    done = nxt["done"].squeeze(-1)
    # the two envs do not lose their lives at the same steps, so resets were partial
    assert not torch.equal(done[0], done[1])
    for i in range(2):
        ends = done[i].nonzero().squeeze(-1).tolist()
        over = nxt["game_over"][i].squeeze(-1)
        assert torch.equal(nxt["terminated"][i], nxt["done"][i])
        assert over[ends].tolist()[:3] == [False, False, True]
        end = ends[2]
        assert nxt["episode_score"][i, end].item() == nxt["reward"][i, : end + 1].sum().item()
        for t in ends:
            if t + 1 == 420:
                continue
            stack = batch["pixels"][i, t + 1]
            assert all(torch.equal(stack[k], stack[0]) for k in range(4))
            other = 1 - i
            if not done[other, t]:
                # the other env was not reset: its stack keeps moving
                assert torch.equal(batch["pixels"][other, t + 1], nxt["pixels"][other, t])
        assert batch["lives"][i, end + 1].item() == 3
        assert batch["episode_score"][i, end + 1].item() == 0.0


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_device_places_outputs():
    env = make_atari_env("Pong", seed=0, device="cuda")
    td = env.rollout(2)
    assert td["pixels"].device.type == "cuda"
    assert td["next", "episode_score"].device.type == "cuda"
