"""Speed of the testing score's play: the lean batch-1 loop against TorchRL's loop.

Both play the paper's testing set-up (one Pong env, sampled actions, the paper's
network on one thread): ``play_gym_games`` on the gymnasium env with the network
called directly (what ``eval.num_envs=1`` uses), and ``testing_score`` through
TorchRL's env and the ``ProbabilisticActor`` (what the trainer used before, and
what ``eval.num_envs>1`` uses). Repeats are interleaved and the best of each is
kept, since the machine is shared. Prints one JSON object with steps/s, their
ratio and the wall time of the paper's 125,000-step test at each rate.

    python benchmarks/testing.py --steps 5000 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from torchrl_saev.envs import make_atari_env
from torchrl_saev.envs.atari import make_gym_atari_env
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.training.testing_score import play_gym_games, testing_score

PAPER_TEST_STEPS = 125_000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--game", default="Pong")
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(1)  # as the testing process runs
    modules = make_a3c_modules(6 if args.game == "Pong" else 9)
    gym_env = make_gym_atari_env(args.game)
    gym_env.reset(seed=0)
    torchrl_env = make_atari_env(args.game, seed=0)
    generator = torch.Generator().manual_seed(0)
    players = {
        "lean_gym_loop": lambda: play_gym_games(gym_env, modules.network, args.steps, generator),
        "torchrl_loop": lambda: testing_score(torchrl_env, modules.actor, args.steps),
    }
    best = {name: 0.0 for name in players}
    for _ in range(args.repeats):
        for name, play in players.items():
            start = time.perf_counter()
            play()
            best[name] = max(best[name], args.steps / (time.perf_counter() - start))
    result = {f"{name}_steps_per_s": round(rate, 1) for name, rate in best.items()}
    result["lean_vs_torchrl"] = round(best["lean_gym_loop"] / best["torchrl_loop"], 3)
    result.update(
        {f"{name}_125k_test_s": round(PAPER_TEST_STEPS / rate, 1) for name, rate in best.items()}
    )
    print(json.dumps(result))


if __name__ == "__main__":
    main()
