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

- with ``--sil DEMO_ROOT``: ``sil_loop_a3c_steps_per_s``, the A3C agent steps/s of
  A3CTB+SIL with the Pong demonstrations in D and the SIL thread on,
  ``sil_loop_sample_ratio`` (SIL:A3C samples), ``sil_loop_rounds_per_s``,
  ``sil_round_s`` (one SIL round alone), ``sil_compute_share`` (the rounds' share of
  one core) and ``sil_loop_a3c_expected``, the A3C rate the SIL thread's own compute
  leaves: ``full_loop_steps_per_s * (1 - sil_compute_share)``.

``--optim-kind`` (``tf`` or ``torch``) is the RMSProp of the learner and the full loop,
``--precision`` (``fp32`` or ``bf16``) their arithmetic, and the floor's
(``benchmarks/precision.py`` compares the two on the learners alone).
``--compare-optim N`` measures only the learner and the optimizer step alone, with
each kind, interleaved N times (the machine may be shared and its load drifts), and
prints the best of N of each: ``learner_samples_per_s_{tf,torch}``,
``learner_tf_vs_torch`` and ``step_ms_{tf,torch}_{compiled,eager}`` (one RMSProp step
of the 88x88 network's parameters, without the gradient clipping).

Usage: ``python benchmarks/throughput.py [--steps 20000] [--workers 1] [--optim-kind tf]
[--compare-optim 5] [--sil ../shared/atari_human_demo]``
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

from torchrl_saev.envs import make_atari_env
from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.models.precision import PRECISIONS, precision_autocast
from torchrl_saev.objectives import TBA3CLoss
from torchrl_saev.train import CONF_DIR, run
from torchrl_saev.training.a3c_learner import A3CLearner
from torchrl_saev.training.config import OptimConfig
from torchrl_saev.training.optim import OPTIMIZERS, CompiledStep, make_optimizer
from torchrl_saev.training.shared_parameters import SharedParameters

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


def trainer_loss(modules) -> TBA3CLoss:
    """The A3CTB loss on ``modules`` as the trainer builds it, its targets compiled
    (``loss.compile_targets: true``); eager, they took 12% of an update here
    (benchmarks/profile_loop.py --learner)."""
    loss = TBA3CLoss(modules.actor, modules.critic)
    loss.make_value_estimator(value_transform=paper_value_transform(), compile=True)
    return loss


def learner_samples_per_s(updates: int, kind: str, precision: str = "fp32") -> float:
    # each compiled step guards on its optimizer object, and the compiled versions of
    # torch's shared step wrapper are capped: forget the previous measurements' ones
    torch._dynamo.reset()
    modules = make_a3c_modules(NUM_ACTIONS)
    learner = A3CLearner(
        trainer_loss(modules),
        SharedParameters.from_config(modules.network.parameters(), _optim_cfg(kind)),
        precision=precision,
    )
    segment = fake_segment()
    for _ in range(3):  # warm-up (and compilation of the optimizer step)
        learner.update(segment)
    start = time.perf_counter()
    for _ in range(updates):
        learner.update(segment)
    return updates * T_MAX / (time.perf_counter() - start)


def floor_samples_per_s(iterations: int, precision: str = "fp32") -> float:
    network = make_a3c_modules(NUM_ACTIONS).network
    batch = torch.randint(0, 256, (T_MAX + 1, 4, 88, 88), dtype=torch.uint8)
    autocast = precision_autocast(precision, "cpu")
    for _ in range(2):  # warm-up
        with autocast():
            logits, value = network(batch)
        (logits.sum() + value.sum()).backward()
    start = time.perf_counter()
    for _ in range(iterations):
        with autocast():
            logits, value = network(batch)
        (logits.sum() + value.sum()).backward()
    return iterations * T_MAX / (time.perf_counter() - start)


def optimizer_step_ms(steps: int, kind: str, compiled: bool) -> float:
    torch._dynamo.reset()  # as in learner_samples_per_s
    params = [p for p in make_a3c_modules(NUM_ACTIONS).network.parameters() if p.requires_grad]
    optimizer = make_optimizer(params, _optim_cfg(kind, compile_step=compiled))
    step = CompiledStep(optimizer) if compiled else optimizer.step
    for p in params:
        p.grad = 1e-3 * torch.randn_like(p)
    for _ in range(3):  # warm-up (and compilation)
        step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return 1e3 * (time.perf_counter() - start) / steps


def compare_optimizers(repeats: int, updates: int) -> dict:
    """The learner and the optimizer step with each ``optim.kind``, best of ``repeats``."""
    rates: dict[str, list[float]] = {kind: [] for kind in OPTIMIZERS}
    step_ms: dict[str, list[float]] = {}
    for _ in range(repeats):
        for kind in OPTIMIZERS:
            rates[kind].append(learner_samples_per_s(updates, kind))
            for compiled in (True, False):
                name = f"step_ms_{kind}_{'compiled' if compiled else 'eager'}"
                step_ms.setdefault(name, []).append(optimizer_step_ms(updates, kind, compiled))
    result = {f"learner_samples_per_s_{kind}": max(rates[kind]) for kind in OPTIMIZERS}
    result["learner_tf_vs_torch"] = (
        result["learner_samples_per_s_tf"] / result["learner_samples_per_s_torch"]
    )
    result.update({name: min(times) for name, times in step_ms.items()})
    result["repeats"] = repeats
    return result


def _optim_cfg(kind: str, compile_step: bool = True) -> OptimConfig:
    return OptimConfig(kind=kind, eps=1e-4, compile_step=compile_step)  # Pong's eps


def _loop_scalars(
    steps: int, overrides: Sequence[str], names: Sequence[str]
) -> tuple[dict[str, list[tuple[int, float]]], float]:
    """Runs ``+exp=pong`` with ``overrides`` for ``steps`` agent steps, testing out of the
    way; returns the logged ``(step, value)`` rows of each scalar in ``names`` (e.g.
    ``train/steps_per_s``) and the wall time of the run."""
    with tempfile.TemporaryDirectory() as tmp:
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            cfg = compose(
                "config",
                overrides=[
                    "+exp=pong",
                    f"run_dir={tmp}",
                    f"total_steps={steps}",
                    "eval.at_start=false",
                    f"eval.interval={10 * steps}",
                    "eval.steps=100",
                    *overrides,
                ],
            )
        start = time.perf_counter()
        run(cfg)
        elapsed = time.perf_counter() - start
        scalars = {}
        for name in names:
            path = Path(tmp) / "logs" / "train" / "scalars" / f"{name}.csv"
            with open(path) as f:
                scalars[name] = [(int(float(row[0])), float(row[1])) for row in csv.reader(f)]
    return scalars, elapsed


def full_loop_windows(
    steps: int,
    workers: int,
    optim_kind: str,
    log_interval: int = 2000,
    overrides: Sequence[str] = (),
) -> tuple[list[tuple[int, float]], float]:
    """Runs the full A3CTB loop for ``steps`` agent steps, testing out of the way, with
    the config ``overrides``.

    Returns the logged ``(step, train/steps_per_s)`` windows, each the rate since the
    previous one (the first includes the actors' start-up), and the wall time of the run.
    """
    settings = [
        "algo=a3ctb",
        "pretrain=none",
        f"collector.num_workers={workers}",
        f"optim.kind={optim_kind}",
        f"logger.log_interval={log_interval}",
        *overrides,
    ]
    scalars, elapsed = _loop_scalars(steps, settings, ["train/steps_per_s"])
    return scalars["train/steps_per_s"], elapsed


def sil_round_s(demo_root: str, rounds: int) -> float:
    """One SIL round (M = 4 minibatches of 512) alone, on D holding the Pong
    demonstrations, as the SIL thread runs it (its own copy of the network)."""
    from torchrl_saev.data import AtariHumanDemos
    from torchrl_saev.return_space import ReturnSpace
    from torchrl_saev.training.atari_parts import AtariSetup, build_modules, build_sil
    from torchrl_saev.training.config import SILConfig

    setup = AtariSetup("Pong", ReturnSpace(), sil=SILConfig(enabled=True, capacity=20_000))
    modules = build_modules(setup)
    sil = build_sil(
        setup, modules, SharedParameters.from_config(modules.network.parameters(), _optim_cfg("tf"))
    )
    demos = AtariHumanDemos("Pong", root=demo_root, download=False, episodes=[2])
    sil.memory.add_demonstrations(demos.data, input_size=88)
    sil.round()  # warm-up (and compilation of the optimizer step)
    start = time.perf_counter()
    for _ in range(rounds):
        sil.round()
    return (time.perf_counter() - start) / rounds


def sil_loop(steps: int, demo_root: str) -> dict:
    """A3CTB+SIL, the demonstrations in D (``+exp=pong pretrain=none``): the A3C agent
    steps/s with the SIL thread on, the SIL:A3C sample ratio and the SIL rounds/s."""
    names = ["train/steps_per_s", "sil/sample_ratio", "sil/rounds"]
    overrides = [
        "pretrain=none",
        f"demos.root={demo_root}",
        "demos.download=false",
        "logger.log_interval=2000",
    ]
    scalars, elapsed = _loop_scalars(steps, overrides, names)
    rates = [rate for _, rate in scalars["train/steps_per_s"]][1:]
    (first_step, first_rounds), (last_step, last_rounds) = (
        scalars["sil/rounds"][1],
        scalars["sil/rounds"][-1],
    )
    rate = sum(rates) / len(rates)
    return {
        "sil_loop_a3c_steps_per_s": rate,
        "sil_loop_sample_ratio": scalars["sil/sample_ratio"][-1][1],
        # rounds per second of training, from the rounds logged between the windows
        "sil_loop_rounds_per_s": (last_rounds - first_rounds) / ((last_step - first_step) / rate),
        "sil_loop_wall_s": elapsed,
    }


def full_loop(steps: int, workers: int, optim_kind: str, precision: str = "fp32") -> dict:
    windows, elapsed = full_loop_windows(
        steps, workers, optim_kind, overrides=[f"precision={precision}"]
    )
    rates = [rate for _, rate in windows]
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
    parser.add_argument("--optim-kind", choices=sorted(OPTIMIZERS), default="tf")
    parser.add_argument(
        "--precision",
        choices=PRECISIONS,
        default="fp32",
        help="the learners' (the full loop refuses bf16 where the CPU has no bf16 units)",
    )
    parser.add_argument(
        "--sil",
        metavar="DEMO_ROOT",
        help="also run A3CTB+SIL with the Pong demonstrations of DEMO_ROOT in D",
    )
    parser.add_argument(
        "--compare-optim",
        type=int,
        metavar="N",
        help="only compare the learner with each optim.kind, best of N interleaved runs",
    )
    args = parser.parse_args()
    machine = f"{platform.machine()}, {torch.get_num_threads()} threads, torch {torch.__version__}"
    if args.compare_optim:
        result = {"machine": machine, **compare_optimizers(args.compare_optim, args.updates)}
        print(json.dumps(result, indent=2))
        return
    result = {
        "machine": machine,
        "optim_kind": args.optim_kind,
        "precision": args.precision,
        "env_steps_per_s": env_steps_per_s(args.env_steps),
        "learner_samples_per_s": learner_samples_per_s(
            args.updates, args.optim_kind, args.precision
        ),
        "floor_samples_per_s": floor_samples_per_s(args.updates, args.precision),
    }
    result.update(full_loop(args.steps, args.workers, args.optim_kind, args.precision))
    if args.sil:
        result.update(sil_loop(args.steps, args.sil))
        result["sil_round_s"] = sil_round_s(args.sil, rounds=5)
        # the share of the learner process's core the SIL rounds take, measured alone
        share = result["sil_loop_rounds_per_s"] * result["sil_round_s"]
        result["sil_compute_share"] = share
        result["sil_loop_a3c_vs_without"] = (
            result["sil_loop_a3c_steps_per_s"] / result["full_loop_steps_per_s"]
        )
        result["sil_loop_a3c_expected"] = result["full_loop_steps_per_s"] * (1 - share)
    result["full_loop_frames_per_s"] = 4 * result["full_loop_steps_per_s"]
    result["full_loop_vs_floor"] = result["full_loop_steps_per_s"] / result["floor_samples_per_s"]
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
