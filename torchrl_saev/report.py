"""``python -m torchrl_saev.report <sweep or run dirs> [--out DIR] [--steps ...] [--threshold S]``

Finds every run under the given directories, draws testing score against training steps (one
line per method: mean over seeds, band of one std; one panel per game) into ``curves.png``
(every method) and ``fig1_baselines.png``, ``fig2_pretrain_all.png``,
``fig3_pretrain_no_fc.png`` (the paper's figures whose methods are present), beside them
``training.png`` (each run's agent steps/s and SIL:A3C sample ratio over time, from its
CSV training log), ``.svg`` too with ``--svg``, and writes ``results.md`` comparing the
methods at equal step budgets.

``--intervals`` writes instead the interval estimates over seeds and their figures
(:mod:`torchrl_saev.reporting.interval_report`, with rliable: ``pip install
'torchrl_saev[report]'``): ``stats.csv`` (each method's IQM over seeds at each test and
over its runs' means of the tests 100k-1M, with 95% stratified bootstrap CIs),
``probability_of_improvement.csv`` (each method over each baseline), ``intervals.md``
(both as markdown tables), the IQM curves with CI bands, the probability of improvement,
the intervals and the performance profile at the last test. The bootstrap is seeded
(``--seed``, ``--reps``): the same runs give the same numbers to the digit. The published
runs' report (``docs/results/stats``) is written with the pages' tables by
``python -m torchrl_saev.reporting.pages docs/results``.

``--status`` lists where each job of a sweep stands instead
(:mod:`torchrl_saev.reporting.status`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.cli.errors import run_command
from torchrl_saev.reporting import (
    ReportError,
    compute_curves,
    find_runs,
    markdown_table,
    paper_figures,
    plot_curves,
    save_figure,
    summarise_runs,
)
from torchrl_saev.reporting.runs import testing_protocol
from torchrl_saev.reporting.status import format_status, sweep_status
from torchrl_saev.reporting.training_log import plot_training_log

if TYPE_CHECKING:  # rliable, which the interval report needs, is the `report` extra
    from torchrl_saev.reporting.interval_report import IntervalOutputs

_SUFFIXES = {"k": 1e3, "m": 1e6, "g": 1e9}


@dataclass(frozen=True)
class ReportOutputs:
    figures: list[Path]
    table: Path
    skipped: list[Path]  # runs with no testing score yet


def parse_steps(text: str) -> int:
    """A step count: ``"1e6"``, ``"5000000"``, ``"5M"`` or ``"500k"``."""
    scale = _SUFFIXES.get(text[-1:].lower(), 1.0)
    number = text[:-1] if scale != 1.0 else text
    try:
        value = float(number) * scale
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid step count {text!r} (expected e.g. 1e6, 5000000, 5M, 500k)"
        ) from None
    if value < 0 or value != int(value):
        raise argparse.ArgumentTypeError(f"step count must be a whole number >= 0, got {text!r}")
    return int(value)


def build_report(
    paths: Sequence[str | Path],
    out: str | Path,
    steps: Sequence[int] = (),
    threshold: float | None = None,
    svg: bool = False,
    per_game: bool = False,
) -> ReportOutputs:
    """Writes the figure(s) and ``results.md`` for the runs under ``paths`` into ``out``;
    with ``per_game`` also ``curves_<game>.png``, one figure per game."""
    runs = find_runs(paths)
    skipped = [r.path for r in runs if not r.has_data]
    if len(skipped) == len(runs):
        raise ReportError(
            f"no run under {', '.join(map(str, paths))} has a testing score yet "
            f"({len(runs)} run(s) with an empty scores.csv)"
        )
    out = Path(out)
    curves = compute_curves(runs)
    note = testing_protocol(r.path for r in runs if r.has_data)
    figures = save_figure(plot_curves(curves, note=note), out, "curves", svg=svg)
    for name, (title, chosen) in paper_figures(curves).items():
        figures += save_figure(plot_curves(chosen, title=title, note=note), out, name, svg=svg)
    for game in sorted({c.game for c in curves}) if per_game else ():
        mine = [c for c in curves if c.game == game]
        figures += save_figure(plot_curves(mine, note=note), out, f"curves_{game}", svg=svg)
    training = plot_training_log(RunDir(r.path) for r in runs)
    if training is not None:
        figures += save_figure(training, out, "training", svg=svg)
    table = out / "results.md"
    table.write_text(markdown_table(summarise_runs(runs, steps, threshold), steps, threshold))
    return ReportOutputs(figures=figures, table=table, skipped=skipped)


def build_interval_report(
    paths: Sequence[str | Path],
    out: str | Path,
    reps: int | None = None,
    seed: int | None = None,
    svg: bool = False,
) -> IntervalOutputs:
    """Writes the interval estimates of the runs under ``paths`` and their figures into
    ``out`` (:mod:`~torchrl_saev.reporting.interval_report`); ``reps`` and ``seed`` default
    to rliable's 50,000 replications and seed 0 (:mod:`~torchrl_saev.reporting.intervals`)."""
    # rliable is the `report` extra: the rest of the command works without it
    from torchrl_saev.reporting import intervals
    from torchrl_saev.reporting.interval_report import write_interval_report

    runs = [r for r in find_runs(paths) if r.has_data]
    reps = intervals.DEFAULT_REPS if reps is None else reps
    if reps < 1:
        raise ReportError(f"--reps must be a whole number >= 1, got {reps}")
    seed = intervals.DEFAULT_SEED if seed is None else seed
    found = intervals.interval_estimates(runs, reps=reps, seed=seed)
    note = testing_protocol(r.path for r in runs)
    return write_interval_report(found, Path(out), note, reps, seed, svg)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m torchrl_saev.report", description=__doc__.split("\n\n")[1]
    )
    parser.add_argument("paths", nargs="+", type=Path, help="sweep or run directories")
    parser.add_argument("--out", type=Path, default=Path("report"), help="output directory")
    parser.add_argument(
        "--steps", nargs="*", type=parse_steps, default=[], help="step budgets, e.g. 1e6 5M"
    )
    parser.add_argument("--threshold", type=float, default=None, help="score to reach")
    parser.add_argument("--svg", action="store_true", help="also write curves.svg")
    parser.add_argument(
        "--per-game", action="store_true", help="also one figure per game: curves_<game>.png"
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    parser.add_argument(
        "--intervals",
        action="store_true",
        help="instead: IQM and probability of improvement over seeds with bootstrap CIs "
        "(stats.csv, probability_of_improvement.csv, intervals.md and their figures)",
    )
    parser.add_argument(
        "--reps", type=int, default=None, help="with --intervals: bootstrap replications"
    )
    parser.add_argument("--seed", type=int, default=None, help="with --intervals: its seed")
    parser.add_argument(
        "--status",
        action="store_true",
        help="instead: list each job (game, method, seed, steps, last score, state, ETA)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    return run_command("report", lambda: _report(args), verbose=args.verbose)


def _report(args: argparse.Namespace) -> int:
    if args.status:
        print(format_status(sweep_status(args.paths)))
        return 0
    if args.intervals:
        made = build_interval_report(args.paths, args.out, args.reps, args.seed, args.svg)
        for path in [*made.tables, *made.figures]:
            print(path)
        return 0
    outputs = build_report(
        args.paths, args.out, args.steps, args.threshold, args.svg, per_game=args.per_game
    )
    for path in outputs.skipped:
        print(f"report: skipped {path}: no testing score yet", file=sys.stderr)
    for path in [*outputs.figures, outputs.table]:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
