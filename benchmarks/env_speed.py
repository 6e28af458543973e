"""Env steps per second of the Atari env, with random actions, printed as JSON.

Measures the plain gymnasium wrapper (no TorchRL), ``make_atari_env`` in one process,
``make_vector_atari_env(.., 8)`` and, for comparison, a TorchRL ``SerialEnv`` of 8
``make_atari_env`` (the alternative ``make_vector_atari_env`` was chosen against).

    python benchmarks/env_speed.py --steps 1000 --repeats 3

The machine may be shared, so each number is the best of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import functools
import json
import time

import numpy as np
import torch
from torchrl.envs import EnvBase, SerialEnv

from torchrl_saev.envs import make_atari_env, make_vector_atari_env
from torchrl_saev.envs.atari import make_gym_atari_env


def gym_steps_per_second(game: str, steps: int) -> float:
    env = make_gym_atari_env(game)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(rng.integers(env.action_space.n))
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def torchrl_steps_per_second(env: EnvBase, steps: int) -> float:
    """Agent steps of every env in the batch per second, through ``env.rollout``."""
    env.set_seed(0)
    env.rollout(2, break_when_any_done=False)  # warm-up: TorchRL validates on first use
    start = time.perf_counter()
    env.rollout(steps, break_when_any_done=False)
    elapsed = time.perf_counter() - start
    env.close()
    return steps * max(env.batch_size.numel(), 1) / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1000, help="agent steps per single env")
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    args = parser.parse_args()
    torch.set_num_threads(1)
    n, steps = args.num_envs, args.steps
    vector_steps = max(steps // n, 1)
    results: dict[str, float] = {}
    for game in ("Pong", "MsPacman"):
        runs = {
            "gymnasium_wrapper": lambda g=game: gym_steps_per_second(g, steps),
            "make_atari_env": lambda g=game: torchrl_steps_per_second(make_atari_env(g), steps),
            f"make_vector_atari_env_{n}": lambda g=game: torchrl_steps_per_second(
                make_vector_atari_env(g, n), vector_steps
            ),
            f"serial_env_{n}": lambda g=game: torchrl_steps_per_second(
                SerialEnv(n, functools.partial(make_atari_env, g)), vector_steps
            ),
        }
        # interleaved repeats, so a burst of load elsewhere hits every variant alike
        for _ in range(args.repeats):
            for name, run in runs.items():
                key = f"{game}/{name}"
                results[key] = max(results.get(key, 0.0), run())
    print(json.dumps({k: round(v, 1) for k, v in results.items()}, indent=2))


if __name__ == "__main__":
    main()
