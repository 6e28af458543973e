"""The paper's testing score: play with sampled actions, average the finished whole games.

Two players measure it. :class:`GymTestingPlayer` is the paper's set-up, one game
stream played batch-1 on the gymnasium env with the network called directly:
measured here (CPU time per agent step, one thread, Pong) the env costs 0.36 ms and
the forward 1.28 ms, while the same loop through TorchRL's env and the
``ProbabilisticActor`` (:func:`testing_score`) costs 2.40 ms, half again as much
for tensordict work. :class:`TorchRLTestingPlayer` plays any TorchRL env, batched
(``eval.num_envs`` > 1) or not, e.g. CartPole in the tests.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import gymnasium as gym
import numpy as np
import torch
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.envs import EnvBase, ExplorationType, set_exploration_type

from torchrl_saev.artefacts.game_video import GameVideo


@dataclass
class TestingScore:
    score: float
    games: int
    steps: int


def _score(finished: list[float], partial: float, played: int) -> TestingScore:
    # no finished game: the running score of the unfinished one(s), as the authors reported
    if finished:
        return TestingScore(sum(finished) / len(finished), len(finished), played)
    return TestingScore(partial, 0, played)


def testing_score(
    env: EnvBase,
    policy: TensorDictModuleBase,
    steps: int,
    *,
    score_key=("next", "episode_score"),
    game_over_key=("next", "game_over"),
) -> TestingScore:
    """Plays ``steps`` agent steps in total over the env's batch with sampled actions.

    The score is the mean over the games that finished (whole games: with
    episodic life the env only resets the game at game over). When no game
    finished it is the running score of the unfinished games, as the authors'
    code reported. Every call starts from fresh games.
    """
    rounds = math.ceil(steps / max(env.batch_size.numel(), 1))
    finished: list[float] = []
    with torch.inference_mode(), set_exploration_type(ExplorationType.RANDOM):
        td = env.reset()
        last = None
        for _ in range(rounds):
            td = policy(td)
            last, td = env.step_and_maybe_reset(td)
            over = last[game_over_key].reshape(-1)
            if over.any():
                finished.extend(last[score_key].reshape(-1)[over].tolist())
    partial = last[score_key].reshape(-1).float().mean().item() if last is not None else 0.0
    return _score(finished, partial, rounds * env.batch_size.numel())


def choose_action(
    network: nn.Module, pixels: np.ndarray, generator: torch.Generator, greedy: bool = False
) -> int:
    """The action ``network`` takes on one stacked observation: sampled from its policy,
    or its most probable one when ``greedy``."""
    out = network(torch.from_numpy(pixels).unsqueeze(0))
    logits = (out[0] if isinstance(out, tuple) else out).reshape(-1)
    if greedy:
        return int(logits.argmax())
    return int(torch.multinomial(torch.softmax(logits, 0), 1, generator=generator))


def play_gym_games(
    env: gym.Env,
    network: nn.Module,
    steps: int,
    generator: torch.Generator,
    video: GameVideo | None = None,
) -> TestingScore:
    """:func:`testing_score` on one gymnasium env, batch 1, with no tensordict in the loop.

    ``env`` reports ``info["episode_score"]`` and ``info["game_over"]`` as
    :class:`~torchrl_saev.envs.atari.AtariFrames` does; ``network(pixels)`` returns the
    policy logits first (``(logits, value)`` for the paper's network). A life lost
    with episodic life ends the step's episode, not the game: the env's reset continues
    the game. With ``video``, the first game's screens (``env.screen()``) go into it
    until that game is over, or the steps run out.
    """
    finished: list[float] = []
    obs, info = env.reset()
    if video is not None:
        video.add(env.screen())
    with torch.inference_mode():
        for _ in range(steps):
            obs, _, terminated, truncated, info = env.step(
                choose_action(network, obs["pixels"], generator)
            )
            if video is not None and video.recording:
                video.add(env.screen())
            if bool(info["game_over"][0]):
                finished.append(float(info["episode_score"][0]))
                if video is not None and video.recording:
                    video.end_game(finished[-1])
                obs, info = env.reset()
            elif terminated or truncated:
                obs, _ = env.reset()
    if video is not None and video.recording:
        video.end_game(float(info["episode_score"][0]))
    return _score(finished, float(info["episode_score"][0]), steps)


class TestingPlayer(Protocol):
    """Plays testing games with weights it is handed (the trainer's snapshot)."""

    def load_state_dict(self, state: Mapping[str, torch.Tensor]) -> None: ...

    def play(self, steps: int, video: GameVideo | None = None) -> TestingScore: ...


class GymTestingPlayer:
    """The paper's testing: one gymnasium env, batch-1 forwards (:func:`play_gym_games`)."""

    def __init__(self, env: gym.Env, network: nn.Module, seed: int):
        self.env = env
        self.network = network
        self.generator = torch.Generator().manual_seed(seed)
        env.reset(seed=seed)

    def load_state_dict(self, state: Mapping[str, torch.Tensor]) -> None:
        self.network.load_state_dict(state)

    def play(self, steps: int, video: GameVideo | None = None) -> TestingScore:
        return play_gym_games(self.env, self.network, steps, self.generator, video)


class TorchRLTestingPlayer:
    """Any TorchRL env and tensordict policy (:func:`testing_score`)."""

    def __init__(
        self,
        env: EnvBase,
        network: nn.Module,
        policy: TensorDictModuleBase,
        *,
        score_key=("next", "episode_score"),
        game_over_key=("next", "game_over"),
    ):
        self.env = env
        self.network = network
        self.policy = policy
        self.score_key = score_key
        self.game_over_key = game_over_key

    def load_state_dict(self, state: Mapping[str, torch.Tensor]) -> None:
        self.network.load_state_dict(state)

    def play(self, steps: int, video: GameVideo | None = None) -> TestingScore:
        if video is not None:
            raise ValueError("eval.video records the one-env testing player: set eval.num_envs=1")
        return testing_score(
            self.env,
            self.policy,
            steps,
            score_key=self.score_key,
            game_over_key=self.game_over_key,
        )


@dataclass(frozen=True)
class GymTesting:
    """How to build a :class:`GymTestingPlayer` (picklable, for the testing process).

    ``make_env()`` returns the gymnasium env; the player uses the trainer's
    ``network`` (a copy of it in the testing process).
    """

    make_env: Callable[[], gym.Env]
    seed: int

    def build(self, network: nn.Module, policy: TensorDictModuleBase) -> GymTestingPlayer:
        return GymTestingPlayer(self.make_env(), network, self.seed)


@dataclass(frozen=True)
class TorchRLTesting:
    """How to build a :class:`TorchRLTestingPlayer` on ``make_env(num_envs=, seed=)``."""

    make_env: Callable[..., EnvBase]
    num_envs: int
    seed: int
    score_key: tuple = ("next", "episode_score")
    game_over_key: tuple = ("next", "game_over")

    def build(self, network: nn.Module, policy: TensorDictModuleBase) -> TorchRLTestingPlayer:
        env = self.make_env(num_envs=self.num_envs, seed=self.seed)
        return TorchRLTestingPlayer(
            env, network, policy, score_key=self.score_key, game_over_key=self.game_over_key
        )
