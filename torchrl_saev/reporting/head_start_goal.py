"""Issue 27's goal, checked on collected runs: a pre-trained agent that is above every
baseline run at every test from ``first`` agent steps on, at no test there more than
``1 - floor`` below its own step-0 score, and above its step-0 score at its last test.

Each baseline run counts on its own (two seeds of the A3CTB+SIL baseline are two runs to
be above), and a test is matched by its step as the tables print it (``100k`` for 100,160):

    python -m torchrl_saev.reporting.head_start_goal \
        docs/results/head_start/runs/MsPacman_sl_all_kl_decay_500k_s0 \
        --baselines docs/results/runs/MsPacman_baseline_s0 docs/results/runs/MsPacman_baseline_s1 \
            docs/results/runs/MsPacman_baseline_demos_s0

prints one row per run: the tests at which it is not above every baseline (and by how
much it is below the highest), its lowest test and its last one as fractions of step 0,
and whether the goal is met. ``--seed-means`` checks instead each method's mean over its
seeds (the runs of one game and method) against each baseline method's mean over its seeds.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from torchrl_saev.cli.errors import run_command
from torchrl_saev.reporting.results_page import PublishedRun
from torchrl_saev.reporting.runs import ReportError, format_steps, markdown_row


@dataclass(frozen=True)
class Shortfall:
    """A test at which the run is not above every baseline: the highest baseline there."""

    test: str
    score: float
    baseline: str
    baseline_score: float

    def __str__(self) -> str:
        gap = self.baseline_score - self.score
        return f"{self.test}: {self.score:.0f} ({gap:.0f} below `{self.baseline}`)"


@dataclass(frozen=True)
class GoalCheck:
    """What the goal asks of one run, measured; :attr:`met` is the verdict."""

    run: str
    step0: float
    tests: tuple[str, ...]
    shortfalls: tuple[Shortfall, ...]
    lowest: float
    last: float
    floor: float

    @property
    def met(self) -> bool:
        kept = self.lowest >= self.floor * self.step0
        return not self.shortfalls and kept and self.last > self.step0


#: a run's testing curve as the goal reads it: test step -> score
Curve = dict[int, float]


def by_test(curve: Curve) -> dict[str, float]:
    """``curve`` keyed by its steps as the tables print them, in step order."""
    return {format_steps(step): score for step, score in sorted(curve.items())}


def check_goal(
    name: str,
    curve: Curve,
    baselines: Mapping[str, Curve],
    first: int = 100_000,
    floor: float = 0.8,
) -> GoalCheck:
    """The goal on the run ``name``'s ``curve`` against each of ``baselines`` (name ->
    curve), from the test at ``first`` steps on."""
    scores = by_test(curve)
    if "0" not in scores:
        raise ReportError(f"{name}: no step-0 test in its scores.csv; the goal needs one")
    tests = tuple(dict.fromkeys(format_steps(s) for s in sorted(curve) if s >= first))
    if not tests:
        raise ReportError(f"{name}: no test at or after {format_steps(first)} steps")
    against = {b: by_test(c) for b, c in baselines.items()}
    shortfalls = []
    for test in tests:
        missing = [b for b, s in against.items() if test not in s]
        if missing:
            raise ReportError(
                f"{name}: baseline {', '.join(missing)} has no test at {test} "
                f"(the run's tests: {', '.join(tests)})"
            )
        baseline, best = max(((b, s[test]) for b, s in against.items()), key=lambda x: x[1])
        if scores[test] <= best:
            shortfalls.append(Shortfall(test, scores[test], baseline, best))
    return GoalCheck(
        run=name,
        step0=scores["0"],
        tests=tests,
        shortfalls=tuple(shortfalls),
        lowest=min(scores[t] for t in tests),
        last=scores[tests[-1]],
        floor=floor,
    )


def curves(runs: Sequence[PublishedRun]) -> dict[str, Curve]:
    """Each run's curve under its folder's name."""
    return {run.path.name: dict(run.scores) for run in runs}


def first_steps(runs: Sequence[PublishedRun]) -> dict[str, int]:
    """Each printed test step (``100k``) of ``runs``: the earliest step it stands for."""
    steps: dict[str, int] = {}
    for run in runs:
        for step in run.scores:
            label = format_steps(step)
            steps[label] = min(step, steps.get(label, step))
    return steps


def seed_means(runs: Sequence[PublishedRun]) -> dict[str, Curve]:
    """One curve per game and method: the mean over its runs (its seeds) at each test that
    every one of them has, under ``"<method>, <game>, mean of <n> seeds"``."""
    groups: dict[tuple[str, str], list[PublishedRun]] = {}
    for run in runs:
        groups.setdefault((run.game, run.method), []).append(run)
    means = {}
    for (game, method), group in groups.items():
        tests = [by_test(r.scores) for r in group]
        steps = first_steps(group)
        common = [t for t in tests[0] if all(t in other for other in tests)]
        name = f"{method}, {game}, mean of {len(group)} seed{'s' if len(group) > 1 else ''}"
        means[name] = {steps[t]: sum(s[t] for s in tests) / len(tests) for t in common}
    return means


def goal_table(checks: Sequence[GoalCheck]) -> list[str]:
    """One markdown row per checked run."""
    lines = [
        markdown_row(
            [
                "run",
                "step 0",
                "above every baseline at",
                "not above at",
                "lowest test / step 0",
                "last test / step 0",
                "goal",
            ]
        ),
        markdown_row(["---"] * 7),
    ]
    for c in checks:
        above = len(c.tests) - len(c.shortfalls)
        lines.append(
            markdown_row(
                [
                    f"`{c.run}`",
                    f"{c.step0:.1f}",
                    f"{above} of {len(c.tests)} tests ({c.tests[0]}-{c.tests[-1]})",
                    "; ".join(map(str, c.shortfalls)) or "none",
                    f"{c.lowest / c.step0:.2f} (floor {c.floor:.2f})",
                    f"{c.last / c.step0:.2f}",
                    "met" if c.met else "missed",
                ]
            )
        )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m torchrl_saev.reporting.head_start_goal")
    parser.add_argument("runs", nargs="+", type=Path, help="collected runs to check")
    parser.add_argument("--baselines", nargs="+", type=Path, required=True)
    parser.add_argument("--first", type=int, default=100_000, help="first test that counts")
    parser.add_argument("--floor", type=float, default=0.8, help="lowest test / step 0 allowed")
    parser.add_argument(
        "--seed-means",
        action="store_true",
        help="check each method's mean over its seeds against each baseline's mean",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    args = parser.parse_args(argv)

    def work() -> int:
        read = seed_means if args.seed_means else curves
        baselines = read([PublishedRun(p) for p in args.baselines])
        runs = read([PublishedRun(p) for p in args.runs])
        checks = [check_goal(n, c, baselines, args.first, args.floor) for n, c in runs.items()]
        print("\n".join(goal_table(checks)))
        return 0

    return run_command("head_start_goal", work, verbose=args.verbose)


if __name__ == "__main__":
    sys.exit(main())
