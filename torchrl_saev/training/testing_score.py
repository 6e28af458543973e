"""The paper's testing score: play with sampled actions, average the finished whole games."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase, ExplorationType, set_exploration_type


@dataclass
class TestingScore:
    score: float
    games: int
    steps: int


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
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        td = env.reset()
        last = None
        for _ in range(rounds):
            td = policy(td)
            last, td = env.step_and_maybe_reset(td)
            over = last[game_over_key].reshape(-1)
            if over.any():
                finished.extend(last[score_key].reshape(-1)[over].tolist())
    played = rounds * env.batch_size.numel()
    if finished:
        return TestingScore(sum(finished) / len(finished), len(finished), played)
    partial = last[score_key].reshape(-1).float().mean().item() if last is not None else 0.0
    return TestingScore(partial, 0, played)
