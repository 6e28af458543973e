"""Our full training loop against Stable-Baselines3's A2C on Pong; prints one JSON object.

- ``sb3``: SB3's A2C on ``make_atari_env("PongNoFrameskip-v4", n_envs=16, seed=0)`` (a
  ``DummyVecEnv``) and ``VecFrameStack(n_stack=4)``, with TF-like RMSprop (eps 1e-5), all
  else SB3's defaults. ``--sb3-network`` picks its network:

  - ``paper`` (the default; equal work): the paper's network, as ours computes it. Frames
    are 88x88 (``wrapper_kwargs=dict(screen_size=88)``); the features extractor is our
    :class:`~torchrl_saev.models.a3c.A3CTrunk` (SAME padding, 7744 -> 512, channels-last
    weights), which scales by 1/255 itself, hence ``normalize_images=False``;
    ``net_arch=[]`` makes SB3's heads single linear layers on fc1's features, as fc2 and
    fc3; ``n_steps=20`` is t_max. Both loops then run the same forward, backward and
    optimizer work per agent step, and the ratio measures the loops.
  - ``nature``: what an SB3 user runs on Atari, ``A2C("CnnPolicy", env, n_steps=5)``: the
    Nature CNN (VALID padding, 3136 -> 512) on 84x84 frames, about a third of our
    network's fc1 and a quarter of its steps' segment length.

  After a warm-up ``learn(--warmup)``, ``learn(--steps, reset_num_timesteps=False)`` is
  timed. One agent step is one step of each env of the vec env (4 frames), as ours.
- ``ours``: ``torchrl_saev.train.run`` on ``+exp=pong algo=a3ctb pretrain=none`` (16
  actors, t_max 20), testing out of the way as in ``throughput.py``; the rate over the
  ``--steps`` agent steps after the first ``--warmup`` ones, from the training log.
  ``--precision bf16`` runs our learner with ``precision=bf16`` (what a user whose CPU has
  bf16 units can pick; SB3 has no such option and stays fp32): no longer equal arithmetic,
  so its pairs are reported apart from the equal-work ones.
- ``costs`` (one run after each pair, since the load drifts): ``ideal_steps_per_s`` =
  2 / (t_env + t_actor + t_learner), the rate if the per-agent-step costs, each measured
  alone on one thread, were spread over the two cores with nothing lost: one agent step of
  the actors' 16 Pong envs stepped as one batch (random actions, as one collector worker
  steps them), one state of the A3C actor's forward on a batch of 16 (no grad), one learner
  sample (A3CTB update of a 20-step segment); ``learner_vs_floor``, the learner's samples/s
  over the network's forward+backward floor; and ``learner_alone_samples_per_s``, the
  learner alone on torch's threads (the loop's learner's) with nothing else running.
- ``pairs``: each interleaved pair with its ratio, each side's fraction of the ideal, and
  the two ceilings that a ratio of ``--goal`` (1.3 by default) must fit under. Our loop
  makes one learner sample per agent step and runs its updates one after the other (each
  segment's gradient at the parameters the previous update left), so it cannot run faster
  than its learner alone on both cores, nor than the ideal. ``goal_vs_learner_alone`` and
  ``goal_vs_ideal`` are the rate the goal asks for (``--goal`` times SB3's) over each
  ceiling: above 1, no schedule of these costs reaches it on this machine.

Each run is its own subprocess (neither inherits the other's threads or allocations), run
one after the other, ``--repeats`` times interleaved (sb3, ours, costs, sb3, ...) since a
shared machine's load drifts; the medians are compared, and ``pair_ratios`` gives each
interleaved pair's ours / sb3.

Needs the ``bench`` extra: ``pip install -e '.[bench]'``.

Usage: ``python benchmarks/peers.py [--sb3-network paper|nature] [--precision fp32|bf16]
[--steps 38400] [--warmup 4000] [--repeats 3]``
"""

from __future__ import annotations

import argparse
import importlib.metadata
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NUM_ACTORS = 16  # both sides: SB3's n_envs and our collector.num_actors (+exp=pong default)
# agent steps per batch of our loop (16 actors x t_max 20): --steps and --warmup are rounded
# up to whole batches, which are also whole SB3 rollouts (16 x n_steps 5), so both sides
# time the same number of agent steps
BATCH = 320
ROLES = ("sb3", "ours", "costs")
#: SB3's side per --sb3-network: frame size, n_steps, and whether it runs the paper's network
SB3_NETWORKS = {
    "paper": {"screen_size": 88, "n_steps": 20, "paper_network": True},
    "nature": {"screen_size": 84, "n_steps": 5, "paper_network": False},
}


def paper_features_extractor() -> type:
    """SB3's features extractor running our :class:`A3CTrunk` (a factory: SB3 is optional,
    and its base class is needed to define the class)."""
    import torch
    from gymnasium import spaces
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    from torchrl_saev.models.a3c import A3CTrunk

    class PaperTrunk(BaseFeaturesExtractor):
        def __init__(self, observation_space: spaces.Box, input_size: int = 88):
            trunk = A3CTrunk(input_size, frame_stack=observation_space.shape[0])
            super().__init__(observation_space, features_dim=trunk.fc1.out_features)
            self.trunk = trunk

        def forward(self, observations: torch.Tensor) -> torch.Tensor:
            return self.trunk(observations)

    return PaperTrunk


def sb3_policy_kwargs(paper_network: bool) -> dict:
    from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

    kwargs = dict(optimizer_class=RMSpropTFLike, optimizer_kwargs=dict(eps=1e-5))
    if paper_network:
        kwargs.update(
            features_extractor_class=paper_features_extractor(),
            normalize_images=False,  # A3CTrunk divides by 255 itself
            net_arch=[],
        )
    return kwargs


def sb3_steps_per_s(steps: int, warmup: int, network: str) -> dict:
    """SB3's A2C on Pong: agent steps/s of ``learn`` after a warm-up ``learn``."""
    import ale_py
    import gymnasium as gym
    import torch
    from stable_baselines3 import A2C
    from stable_baselines3.common.env_util import make_atari_env
    from stable_baselines3.common.vec_env import VecFrameStack

    setting = SB3_NETWORKS[network]
    gym.register_envs(ale_py)  # gymnasium >= 1.0 no longer finds the ALE ids by itself
    envs = make_atari_env(
        "PongNoFrameskip-v4",
        n_envs=NUM_ACTORS,
        seed=0,
        wrapper_kwargs=dict(screen_size=setting["screen_size"]),
    )
    env = VecFrameStack(envs, 4)
    model = A2C(
        "CnnPolicy",
        env,
        n_steps=setting["n_steps"],
        policy_kwargs=sb3_policy_kwargs(setting["paper_network"]),
    )
    if setting["paper_network"]:
        # after SB3's orthogonal init, which cannot write channels-last weights; the
        # optimizer keeps the same Parameter objects
        model.policy.features_extractor.trunk.to(memory_format=torch.channels_last)
    model.learn(total_timesteps=warmup)
    first = model.num_timesteps
    start = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    elapsed = time.perf_counter() - start
    timed = model.num_timesteps - first
    env.close()
    return {
        "steps_per_s": timed / elapsed,
        "timed_steps": timed,
        "timed_s": elapsed,
        "warmup_steps": first,
        "network": network,
        "observation_shape": list(model.observation_space.shape),  # as the policy sees it
        "parameters": sum(p.numel() for p in model.policy.parameters()),
        "torch_threads": torch.get_num_threads(),
        "device": str(model.device),
    }


def ours_steps_per_s(steps: int, warmup: int, precision: str = "fp32") -> dict:
    """Our full loop: agent steps/s over the ``steps`` after the first ``warmup``."""
    import throughput  # benchmarks/ is on sys.path: it is this script's directory
    import torch

    assert BATCH == NUM_ACTORS * throughput.T_MAX, "BATCH is the loop's batch"
    # log_interval=1 logs every batch, so the warm-up ends on a batch boundary
    windows, wall = throughput.full_loop_windows(
        warmup + steps, 1, "tf", log_interval=1, overrides=[f"precision={precision}"]
    )
    timed, seconds, previous = 0, 0.0, 0
    for step, rate in windows:
        if previous >= warmup:
            timed += step - previous
            seconds += (step - previous) / rate  # a window's time from its steps and rate
        previous = step
    return {
        "steps_per_s": timed / seconds,
        "timed_steps": timed,
        "timed_s": seconds,
        "warmup_steps": warmup,
        "wall_s": wall,
        "precision": precision,
        # the learner's (this process's); the collector worker runs TorchRL's
        # num_sub_threads=1 (training/collector.py), the testing process 1
        "torch_threads": torch.get_num_threads(),
        "collector_worker_threads": 1,
    }


def actor_s_per_state(batches: int) -> float:
    """The A3C actor's forward (with sampling) on batches of 16 states, per state."""
    import throughput
    import torch
    from tensordict import TensorDict

    from torchrl_saev.models import make_a3c_modules

    actor = make_a3c_modules(throughput.NUM_ACTIONS).actor
    pixels = torch.randint(0, 256, (NUM_ACTORS, 4, 88, 88), dtype=torch.uint8)
    with torch.no_grad():  # as the collector's actors
        for _ in range(3):  # warm-up
            actor(TensorDict({"pixels": pixels}, [NUM_ACTORS]))
        start = time.perf_counter()
        for _ in range(batches):
            actor(TensorDict({"pixels": pixels}, [NUM_ACTORS]))
    return (time.perf_counter() - start) / (batches * NUM_ACTORS)


def vector_env_s_per_step(steps: int) -> float:
    """Seconds per agent step of the actors' env: the 16 Pong envs one collector worker
    steps together (random actions), as the loop runs them; one env alone costs more
    per step (0.63 against 0.40 ms here), since TorchRL converts one batch per step."""
    import torch

    from torchrl_saev.return_space import ReturnSpace
    from torchrl_saev.training.atari_parts import AtariEnvMaker

    env = AtariEnvMaker("Pong", return_space=ReturnSpace())(num_envs=NUM_ACTORS, seed=0)
    td = env.reset()
    batches = max(steps // NUM_ACTORS, 1)
    with torch.no_grad():
        for _ in range(5):  # warm-up
            _, td = env.step_and_maybe_reset(env.rand_action(td))
        start = time.perf_counter()
        for _ in range(batches):
            _, td = env.step_and_maybe_reset(env.rand_action(td))
        elapsed = time.perf_counter() - start
    env.close()
    return elapsed / (batches * NUM_ACTORS)


def per_step_costs(env_steps: int, updates: int, threads: int) -> dict:
    """Seconds per agent step of each part of the loop, measured alone."""
    import throughput
    import torch

    # the loop's ceiling: its learner alone on the threads it runs on
    learner_alone = throughput.learner_samples_per_s(updates, "tf")
    loop_threads = torch.get_num_threads()
    # the ideal spreads one-thread costs over two cores: a cost measured on two threads
    # would count the parallelism twice
    torch.set_num_threads(threads)
    t_env = vector_env_s_per_step(env_steps)
    t_actor = actor_s_per_state(updates)
    learner = throughput.learner_samples_per_s(updates, "tf")
    floor = throughput.floor_samples_per_s(updates)
    return {
        "t_env_s": t_env,
        "t_actor_s": t_actor,
        "t_learner_s": 1.0 / learner,
        "learner_samples_per_s": learner,
        "floor_samples_per_s": floor,
        "learner_vs_floor": learner / floor,
        "ideal_steps_per_s": 2.0 / (t_env + t_actor + 1.0 / learner),
        "torch_threads": torch.get_num_threads(),
        "learner_alone_samples_per_s": learner_alone,
        "learner_alone_threads": loop_threads,
    }


def pair_summary(sb3: dict, ours: dict, costs: dict, goal: float) -> dict:
    """One interleaved pair's ratio, and the rate ``goal`` x SB3's against the ceilings
    measured right after it."""
    theirs, mine = sb3["steps_per_s"], ours["steps_per_s"]
    ideal, alone = costs["ideal_steps_per_s"], costs["learner_alone_samples_per_s"]
    return {
        "sb3_steps_per_s": theirs,
        "ours_steps_per_s": mine,
        "ours_vs_sb3": mine / theirs,
        "ideal_steps_per_s": ideal,
        "ours_vs_ideal": mine / ideal,
        "sb3_vs_ideal": theirs / ideal,
        "learner_alone_samples_per_s": alone,
        "goal_steps_per_s": goal * theirs,
        "goal_vs_learner_alone": goal * theirs / alone,
        "goal_vs_ideal": goal * theirs / ideal,
    }


def child(args: argparse.Namespace) -> None:
    if args.role == "sb3":
        result = sb3_steps_per_s(args.steps, args.warmup, args.sb3_network)
    elif args.role == "ours":
        result = ours_steps_per_s(args.steps, args.warmup, args.precision)
    else:
        result = per_step_costs(args.env_steps, args.updates, args.cost_threads)
    Path(args.out).write_text(json.dumps(result))


def spawn(role: str, args: argparse.Namespace) -> dict:
    """Runs one role in a fresh interpreter; its output goes to stderr, its result back."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        command = [
            sys.executable,
            str(Path(__file__).resolve()),
            f"--role={role}",
            f"--out={out}",
            f"--steps={args.steps}",
            f"--warmup={args.warmup}",
            f"--env-steps={args.env_steps}",
            f"--updates={args.updates}",
            f"--cost-threads={args.cost_threads}",
            f"--sb3-network={args.sb3_network}",
            f"--precision={args.precision}",
        ]
        start = time.perf_counter()
        # stdout to our stderr: this process's stdout carries only the one JSON object
        subprocess.run(command, check=True, stdout=sys.stderr)
        result = json.loads(out.read_text())
    result["process_s"] = time.perf_counter() - start
    return result


def version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=38_400, help="timed agent steps per run")
    parser.add_argument("--warmup", type=int, default=4_000, help="agent steps before timing")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved sb3/ours pairs")
    parser.add_argument("--env-steps", type=int, default=3_000, help="env steps for t_env")
    parser.add_argument("--updates", type=int, default=100, help="learner/floor/actor iterations")
    parser.add_argument("--cost-threads", type=int, default=1, help="torch threads for costs")
    parser.add_argument(
        "--sb3-network",
        choices=sorted(SB3_NETWORKS),
        default="paper",
        help="SB3's network: the paper's (equal work) or SB3's Nature CNN",
    )
    parser.add_argument(
        "--precision",
        choices=("fp32", "bf16"),
        default="fp32",
        help="our learner's precision (SB3 runs fp32); bf16 is not equal arithmetic",
    )
    parser.add_argument(
        "--goal", type=float, default=1.3, help="ours/SB3 ratio checked against the ceilings"
    )
    parser.add_argument("--role", choices=ROLES, help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    args.steps = -(-args.steps // BATCH) * BATCH
    args.warmup = -(-args.warmup // BATCH) * BATCH
    if args.role:
        child(args)
        return
    if importlib.util.find_spec("stable_baselines3") is None:
        sys.exit("peers.py needs Stable-Baselines3: pip install -e '.[bench]'")

    start = time.perf_counter()
    sb3_runs, our_runs, cost_runs = [], [], []
    for _ in range(args.repeats):
        sb3_runs.append(spawn("sb3", args))
        our_runs.append(spawn("ours", args))
        cost_runs.append(spawn("costs", args))  # each pair's own: the load drifts
    pairs = [
        pair_summary(b, o, c, args.goal)
        for b, o, c in zip(sb3_runs, our_runs, cost_runs, strict=True)
    ]
    ideal = statistics.median(c["ideal_steps_per_s"] for c in cost_runs)
    sb3 = statistics.median(run["steps_per_s"] for run in sb3_runs)
    ours = statistics.median(run["steps_per_s"] for run in our_runs)
    result = {
        "sb3_steps_per_s": sb3,
        "ours_steps_per_s": ours,
        "ours_vs_sb3": ours / sb3,
        "ideal_steps_per_s": ideal,
        "ours_vs_ideal": ours / ideal,
        "sb3_vs_ideal": sb3 / ideal,
        "sb3_network": args.sb3_network,
        "ours_precision": args.precision,
        "pair_ratios": [pair["ours_vs_sb3"] for pair in pairs],
        "goal": args.goal,
        "pairs": pairs,
        "sb3_runs_steps_per_s": [run["steps_per_s"] for run in sb3_runs],
        "ours_runs_steps_per_s": [run["steps_per_s"] for run in our_runs],
        "costs": cost_runs,
        "sb3_runs": sb3_runs,
        "ours_runs": our_runs,
        "steps": args.steps,
        "warmup": args.warmup,
        "repeats": args.repeats,
        "machine": {
            "platform": platform.platform(),
            "cores": os.cpu_count(),
            "python": platform.python_version(),
            "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
            "torch_threads": {
                "sb3": sb3_runs[0]["torch_threads"] if sb3_runs else None,
                "ours_learner": our_runs[0]["torch_threads"] if our_runs else None,
                "ours_collector_worker": 1,
                "costs": cost_runs[0]["torch_threads"] if cost_runs else None,
            },
            "versions": {p: version(p) for p in ("torch", "torchrl", "stable_baselines3")},
        },
        "total_s": time.perf_counter() - start,
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
