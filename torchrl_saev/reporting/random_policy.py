"""A uniformly random policy's testing score, played as the runs' testing score is.

``python -m torchrl_saev.reporting.random_policy --game MsPacman --steps 25000
[--out random.csv]`` plays one env for ``--steps`` agent steps with uniformly sampled
actions and prints (or appends to ``--out``) ``game,steps,seed,score,games``: the floor a
learning curve starts from, on the same protocol as ``eval.num_envs=1``.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from pathlib import Path

import torch
from torch import nn

from torchrl_saev.envs import resolve_game
from torchrl_saev.training.atari_parts import AtariEnvMaker
from torchrl_saev.training.config import EnvConfig
from torchrl_saev.training.testing_score import GymTestingPlayer, TestingScore

RANDOM_HEADER = ("game", "steps", "seed", "score", "games")


class UniformPolicy(nn.Module):
    """Equal logits for every action: the testing player samples uniformly."""

    def __init__(self, num_actions: int):
        super().__init__()
        self.num_actions = num_actions

    def forward(self, pixels: torch.Tensor) -> torch.Tensor:
        return torch.zeros(pixels.shape[0], self.num_actions)


def random_policy_score(
    game: str, steps: int, seed: int = 10_000, env: EnvConfig | None = None
) -> TestingScore:
    """The testing score of uniformly random actions; ``seed`` defaults to the one the
    trainer's testing env takes for ``seed=0`` (``seed + 10_000``)."""
    gym_env = AtariEnvMaker(resolve_game(game), env or EnvConfig()).gym_env()
    player = GymTestingPlayer(gym_env, UniformPolicy(int(gym_env.action_space.n)), seed)
    return player.play(steps)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m torchrl_saev.reporting.random_policy")
    parser.add_argument("--game", required=True)
    parser.add_argument("--steps", type=int, default=125_000, help="agent steps of play")
    parser.add_argument("--seed", type=int, default=10_000)
    parser.add_argument("--out", type=Path, default=None, help="CSV file to append to")
    args = parser.parse_args(argv)
    score = random_policy_score(args.game, args.steps, args.seed)
    row = [resolve_game(args.game), args.steps, args.seed, f"{score.score:.6g}", score.games]
    if args.out is None:
        csv.writer(sys.stdout).writerow(row)
        return 0
    new = not args.out.exists()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "a", newline="") as f:
        writer = csv.writer(f)
        if new:
            writer.writerow(RANDOM_HEADER)
        writer.writerow(row)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
