"""Throughput of the A3C pipeline on this machine; prints one JSON object.

- ``env_steps_per_s``: ``make_atari_env`` alone, one process, random actions.
- ``learner_samples_per_s``: A3CTB updates of 20-step segments on the 88x88 network
  (TBA3CLoss + clipped RMSProp step), no env.
- ``floor_samples_per_s``: the compute floor, a tight forward+backward loop of the same
  network on batches of 20 (plus the bootstrap state), nothing else.
- ``full_loop_steps_per_s``: ``python -m torchrl_saev.train +exp=pong algo=a3ctb
  pretrain=none`` with 16 actors, after start-up, over ``--steps`` agent steps.
- ``full_loop_vs_floor``: the full loop's agent steps/s over the floor's samples/s
  (each agent step costs one learner sample plus one actor forward).

Usage: ``python benchmarks/throughput.py [--steps 20000] [--workers 1]``
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import tempfile
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

from torchrl_saev.envs import make_atari_env
from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives import TBA3CLoss
from torchrl_saev.train import CONF_DIR, run
from torchrl_saev.training.a3c_learner import A3CLearner
from torchrl_saev.training.global_network import GlobalNetwork

T_MAX = 20
NUM_ACTIONS = 6


def env_steps_per_s(steps: int) -> float:
    env = make_atari_env("Pong", seed=0)
    td = env.reset()
    start = time.perf_counter()
    for _ in range(steps):
        td = env.rand_action(td)
        _, td = env.step_and_maybe_reset(td)
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def fake_segment() -> TensorDict:
    pixels = torch.randint(0, 256, (T_MAX, 4, 88, 88), dtype=torch.uint8)
    done = torch.zeros(T_MAX, 1, dtype=torch.bool)
    return TensorDict(
        {
            "pixels": pixels,
            "action": torch.randint(0, NUM_ACTIONS, (T_MAX,)),
            "next": {
                "pixels": pixels,
                "reward": torch.randn(T_MAX, 1),
                "done": done,
                "terminated": done,
                "truncated": done,
            },
        },
        [T_MAX],
    )


def learner_samples_per_s(updates: int) -> float:
    modules = make_a3c_modules(NUM_ACTIONS)
    loss = TBA3CLoss(modules.actor, modules.critic, value_transform=paper_value_transform())
    learner = A3CLearner(
        loss, GlobalNetwork.from_config(modules.network.parameters(), _optim_cfg())
    )
    segment = fake_segment()
    for _ in range(3):  # warm-up (and compilation of the optimizer step)
        learner.update(segment)
    start = time.perf_counter()
    for _ in range(updates):
        learner.update(segment)
    return updates * T_MAX / (time.perf_counter() - start)


def floor_samples_per_s(iterations: int) -> float:
    network = make_a3c_modules(NUM_ACTIONS).network
    batch = torch.randint(0, 256, (T_MAX + 1, 4, 88, 88), dtype=torch.uint8)
    for _ in range(2):  # warm-up
        logits, value = network(batch)
        (logits.sum() + value.sum()).backward()
    start = time.perf_counter()
    for _ in range(iterations):
        logits, value = network(batch)
        (logits.sum() + value.sum()).backward()
    return iterations * T_MAX / (time.perf_counter() - start)


def _optim_cfg():
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        return compose("config").optim


def full_loop(steps: int, workers: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            cfg = compose(
                "config",
                overrides=[
                    "+exp=pong",
                    "algo=a3ctb",
                    "pretrain=none",
                    f"run_dir={tmp}",
                    f"total_steps={steps}",
                    f"collector.num_workers={workers}",
                    "eval.at_start=false",
                    f"eval.interval={10 * steps}",
                    "eval.steps=100",
                    "logger.log_interval=2000",
                ],
            )
        start = time.perf_counter()
        run(cfg)
        elapsed = time.perf_counter() - start
        path = Path(tmp) / "logs" / "train" / "scalars" / "train" / "steps_per_s.csv"
        with open(path) as f:
            rates = [float(row[1]) for row in csv.reader(f)]
    # the first window includes the actors' start-up
    steady = rates[1:] or rates
    return {
        "full_loop_steps_per_s": sum(steady) / len(steady),
        "full_loop_wall_s": elapsed,
        "full_loop_steps": steps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--workers", type=int, default=1, help="collector.num_workers")
    parser.add_argument("--env-steps", type=int, default=3_000)
    parser.add_argument("--updates", type=int, default=100)
    args = parser.parse_args()
    result = {
        "machine": f"{platform.machine()}, {torch.get_num_threads()} threads, torch "
        f"{torch.__version__}",
        "env_steps_per_s": env_steps_per_s(args.env_steps),
        "learner_samples_per_s": learner_samples_per_s(args.updates),
        "floor_samples_per_s": floor_samples_per_s(args.updates),
    }
    result.update(full_loop(args.steps, args.workers))
    result["full_loop_frames_per_s"] = 4 * result["full_loop_steps_per_s"]
    result["full_loop_vs_floor"] = result["full_loop_steps_per_s"] / result["floor_samples_per_s"]
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
