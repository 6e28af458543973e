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
and whether the goal is met.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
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


def scores_by_test(run: PublishedRun) -> dict[str, float]:
    """The run's testing scores keyed by their printed step, in step order."""
    return {format_steps(step): score for step, score in sorted(run.scores.items())}


def check_goal(
    run: PublishedRun,
    baselines: Sequence[PublishedRun],
    first: int = 100_000,
    floor: float = 0.8,
) -> GoalCheck:
    """The goal on ``run`` against ``baselines`` from the test at ``first`` steps on."""
    scores = scores_by_test(run)
    steps = {format_steps(step): step for step in run.scores}
    if "0" not in scores:
        raise ReportError(f"{run.path}: no step-0 test in its scores.csv; the goal needs one")
    tests = tuple(t for t in scores if steps[t] >= first)
    if not tests:
        raise ReportError(f"{run.path}: no test at or after {format_steps(first)} steps")
    against = {b.path.name: scores_by_test(b) for b in baselines}
    shortfalls = []
    for test in tests:
        missing = [name for name, s in against.items() if test not in s]
        if missing:
            raise ReportError(
                f"{run.path.name}: baseline {', '.join(missing)} has no test at {test} "
                f"(the run's tests: {', '.join(tests)})"
            )
        name, best = max(((n, s[test]) for n, s in against.items()), key=lambda x: x[1])
        if scores[test] <= best:
            shortfalls.append(Shortfall(test, scores[test], name, best))
    return GoalCheck(
        run=run.path.name,
        step0=scores["0"],
        tests=tests,
        shortfalls=tuple(shortfalls),
        lowest=min(scores[t] for t in tests),
        last=scores[tests[-1]],
        floor=floor,
    )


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
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    args = parser.parse_args(argv)

    def work() -> int:
        baselines = [PublishedRun(p) for p in args.baselines]
        checks = [check_goal(PublishedRun(p), baselines, args.first, args.floor) for p in args.runs]
        print("\n".join(goal_table(checks)))
        return 0

    return run_command("head_start_goal", work, verbose=args.verbose)


if __name__ == "__main__":
    sys.exit(main())
