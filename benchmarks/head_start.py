"""What erases a transferred policy in real A3CTB+SIL runs, and what keeps it (issue 18).

Trains one run per variant with the project's own command (``python -m
torchrl_saev.train``), each from the same pre-trained network, with the head-start probe
on (``transfer.probe.interval``: entropy, KL from the transferred policy and accuracy on
the demonstrations every 1,000 agent steps, per-learner update norms and RMSProp's step
sizes), then prints one table. Variants change one thing each:

- ``paper``: the paper's A3CTB+SIL, demonstrations in D;
- ``no_sil``: A3CTB alone; ``sil_no_value``: SIL without its value term;
  ``sil_value_authors``: SIL's value coefficient of the authors' code (0.01, the paper 0.5);
- ``critic_coeff_0``: the A3C critic term off;
- ``ms_held``: RMSProp's mean square held at 1 for the first ``--window`` steps (plain SGD);
- ``lr_low``: the learning rate 10x lower for the first ``--window`` steps;
- ``ms_floor``: RMSProp's mean square floored at ``eps^(t/window)`` in its step (issue 27);
- ``critic_warmup``, ``kl``: the options of the ``transfer`` group.

    python benchmarks/head_start.py run --game Pong --pretrain sl_v --steps 30000 \\
        --out /tmp/head_start --variants paper,no_sil,ms_held
    python benchmarks/head_start.py table /tmp/head_start

A run that was stopped continues (``resume=auto``); the pre-training is the shared cache's.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.training_log import training_scalars


def variants(window: int, kl_coeff: float, kl_decay: int) -> dict[str, list[str]]:
    return {
        "paper": [],
        "no_sil": ["algo=a3ctb"],
        "sil_no_value": ["algo.sil.value_coeff=0"],
        "sil_value_authors": ["algo.sil.value_coeff=0.01"],  # the authors' code's value
        "critic_coeff_0": ["loss.critic_coeff=0"],
        "ms_held": [f"transfer.hold_square_avg_steps={window}"],
        "ms_floor": [f"transfer.square_avg_floor_steps={window}"],
        "lr_low": ["transfer.lr_scale=0.1", f"transfer.lr_scale_steps={window}"],
        "critic_warmup": [f"transfer.critic_warmup={window}"],
        "kl": [f"transfer.kl_coeff={kl_coeff}", f"transfer.kl_decay_steps={kl_decay}"],
    }


def command(args: argparse.Namespace, name: str, extra: list[str]) -> list[str]:
    sil = [] if name == "no_sil" else ["algo=a3ctb_sil", "algo.sil.load_demos=true"]
    overrides = [
        f"game={args.game}",
        *sil,
        f"pretrain={args.pretrain}",
        "transfer=all",
        f"seed={args.seed}",
        f"total_steps={args.steps}",
        "optim.anneal_steps=50_000_000",  # the paper's learning rate at every step
        f"eval.interval={args.eval_interval}",
        f"eval.steps={args.eval_steps}",
        "transfer.probe.interval=1000",
        f"run_dir={Path(args.out) / name}",
        "resume=auto",
        *([f"pretrain.updates={args.pretrain_updates}"] if args.pretrain_updates else []),
        # a given copy is read as it is: Pong id 1's pkl is not public, so a download fails
        *([f"demos.root={args.demo_root}", "demos.download=false"] if args.demo_root else []),
        *extra,
    ]
    return [sys.executable, "-m", "torchrl_saev.train", *overrides]


def run(args: argparse.Namespace) -> None:
    table = variants(args.window, args.kl_coeff, args.kl_decay)
    for name in args.variants.split(","):
        if name not in table:
            sys.exit(f"head_start.py: unknown variant {name!r}; expected one of {list(table)}")
        cmd = command(args, name, table[name])
        print(" ".join(cmd), flush=True)
        subprocess.run(cmd, check=True)
    print_table(Path(args.out), args.at, args.json)


def read_csv(path: Path) -> list[dict[str, float]]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def at_step(rows: list[dict[str, float]], step: int) -> dict[str, float] | None:
    """The first row at or after ``step``."""
    return next((r for r in rows if r["step"] >= step), None)


def window_mean(rows: list[dict[str, float]], key: str, start: int, end: int) -> float | None:
    """The mean of ``key`` over the rows in ``(start, end]`` that had a step of that kind."""
    source = key.split("_", 1)[0]
    values = [r[key] for r in rows if start < r["step"] <= end and r.get(f"{source}_steps", 0) > 0]
    return sum(values) / len(values) if values else None


def summary(run_dir: Path, at: list[int]) -> dict:
    probe = read_csv(run_dir / "head_start.csv")
    scores = read_csv(run_dir / "scores.csv")
    # the training log's entropy is the agent's own states' (one batch), the probe's the
    # demonstrations'
    entropy = [
        {"step": step, "value": value}
        for step, value in training_scalars(RunDir(run_dir), "train/entropy")
    ]
    out: dict = {"run": run_dir.name, "scores": {int(r["step"]): r["score"] for r in scores}}
    for step in at:
        row = at_step(probe, step)
        if row is None:
            continue
        out[step] = {k: row[k] for k in ("entropy", "kl", "demo_accuracy", "eff_step_q50")}
        train = at_step(entropy, step)
        out[step]["train_entropy"] = None if train is None else train["value"]
    for source in ("a3c", "sil"):
        for layer in ("conv1", "fc1", "fc2", "fc3"):
            for kind in ("update", "step"):
                key = f"{source}_{kind}_{layer}"
                out[f"{key}_first_10k"] = window_mean(probe, key, 0, 10_000)
                out[f"{key}_10k_20k"] = window_mean(probe, key, 10_000, 20_000)
    return out


def _cell(value) -> str:
    return "-" if value is None else f"{value:.3g}"


def print_table(out: Path, at: list[int], as_json: bool = False) -> None:
    runs = [summary(d, at) for d in sorted(out.iterdir()) if (d / "head_start.csv").is_file()]
    header = ["variant"]
    header += [f"{m} @{s // 1000}k" for s in at for m in ("entropy", "train entropy", "KL", "acc")]
    header += ["eff step q50 @10k", "fc2 A3C step 0-10k", "fc2 SIL step 0-10k", "scores"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in runs:
        cells = [r["run"]]
        for step in at:
            row = r.get(step, {})
            cells += [
                _cell(row.get("entropy")),
                _cell(row.get("train_entropy")),
                _cell(row.get("kl")),
                _cell(row.get("demo_accuracy")),
            ]
        cells.append(_cell(r.get(at[0], {}).get("eff_step_q50")))
        cells += [_cell(r["a3c_step_fc2_first_10k"]), _cell(r["sil_step_fc2_first_10k"])]
        cells.append(", ".join(f"{s // 1000}k: {v:.1f}" for s, v in sorted(r["scores"].items())))
        print("| " + " | ".join(cells) + " |")
    if as_json:
        print(json.dumps(runs, default=str))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    go = sub.add_parser("run", help="train the variants, then print the table")
    go.add_argument("--game", default="Pong")
    go.add_argument("--pretrain", default="sl_v", help="sl, sl_v, sl_v_ae or ae")
    go.add_argument("--pretrain-updates", type=int, default=None, help="default: the paper's")
    go.add_argument("--steps", type=int, default=30_000)
    go.add_argument("--window", type=int, default=20_000, help="ablations' first steps")
    go.add_argument("--kl-coeff", type=float, default=1.0)
    go.add_argument("--kl-decay", type=int, default=100_000)
    go.add_argument("--eval-interval", type=int, default=50_000)
    go.add_argument("--eval-steps", type=int, default=25_000)
    go.add_argument("--seed", type=int, default=0)
    go.add_argument("--variants", default="paper,no_sil,sil_no_value,critic_coeff_0,ms_held,lr_low")
    go.add_argument("--out", required=True)
    go.add_argument("--demo-root", default=os.environ.get("TORCHRL_SAEV_DEMO_ROOT"))
    go.add_argument("--at", type=int, nargs="+", default=[10_000, 20_000])
    show = sub.add_parser("table", help="print the table of finished or stopped runs")
    show.add_argument("out")
    show.add_argument("--at", type=int, nargs="+", default=[10_000, 20_000])
    for sub_parser in (go, show):
        sub_parser.add_argument("--json", action="store_true", help="also every run's summary")
    args = parser.parse_args()
    if args.command == "run":
        run(args)
    else:
        print_table(Path(args.out), args.at, args.json)


if __name__ == "__main__":
    main()
