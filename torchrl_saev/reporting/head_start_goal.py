"""The head-start goal, checked on collected runs: a pre-trained agent that is above every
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

``--intervals`` checks the goal in its interval form (:func:`check_interval_goal`, with
rliable, :mod:`~torchrl_saev.reporting.intervals`): for each method among the runs against
each baseline method, at every test from ``first`` on, that the method's IQM CI over its
seeds lies wholly above the baseline's and that the CI of its probability of improvement
over the baseline lies above 0.5; per seed of the method, no test there below ``floor``
times the method's step-0 IQM (one step-0 test is as noisy as any other: the seeds' IQM is
the better estimate of where the network starts) and the last test above it; and at least
``--min-seeds`` seeds (5) of the method and of each baseline. It prints where it fails and
by how much.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from torchrl_saev.cli.errors import run_command
from torchrl_saev.reporting.results_page import PublishedRun
from torchrl_saev.reporting.runs import ReportError, find_runs, format_steps, markdown_row

if TYPE_CHECKING:  # rliable, which intervals needs, is the `report` extra
    from torchrl_saev.reporting.intervals import Intervals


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


@dataclass(frozen=True)
class Against:
    """A method against one baseline at each test: by how much the low end of the
    method's IQM CI lies above the high end of the baseline's (``iqm_margin``, in points),
    and the low end of the probability of improvement's CI above 0.5
    (``improvement_margin``); a margin <= 0 fails, NaN is no CI (one run on a side)."""

    baseline: str
    n: int
    iqm_margin: dict[str, float]
    improvement_margin: dict[str, float]


@dataclass(frozen=True)
class SeedKept:
    """One seed of the method from ``first`` on: its lowest test and its last one, as
    fractions of the method's step-0 IQM."""

    seed: int
    lowest_test: str
    lowest: float
    last: float


@dataclass(frozen=True)
class IntervalGoalCheck:
    """What the goal's interval form asks of one method on one game, measured;
    :meth:`failures` says where it fails and by how much, :attr:`met` is the verdict."""

    game: str
    method: str
    n: int
    step0: float
    tests: tuple[str, ...]
    against: tuple[Against, ...]
    seeds: tuple[SeedKept, ...]
    floor: float
    min_seeds: int

    def failures(self) -> list[str]:
        found = []
        if self.n < self.min_seeds:
            found.append(f"{self.n} seed(s) of the method (the goal asks {self.min_seeds})")
        for a in self.against:
            if a.n < self.min_seeds:
                found.append(f"{a.n} seed(s) of `{a.baseline}` (the goal asks {self.min_seeds})")
            found += _margin_failures(a.iqm_margin, f"IQM CI not above `{a.baseline}`'s", 0)
            found += _margin_failures(
                a.improvement_margin, f"P(improvement over `{a.baseline}`) CI not above 0.5", 2
            )
        for s in self.seeds:
            if s.lowest < self.floor:
                found.append(
                    f"seed {s.seed}: {s.lowest_test} at {s.lowest:.2f} of the step-0 IQM "
                    f"(floor {self.floor:.2f})"
                )
            if s.last <= 1.0:
                found.append(f"seed {s.seed}: last test at {s.last:.2f} of the step-0 IQM")
        return found

    @property
    def met(self) -> bool:
        return not self.failures()


def _margin_failures(margins: Mapping[str, float], what: str, digits: int) -> list[str]:
    """``"<what> at 200k (by 31), 300k (no CI)"`` for the tests whose margin fails."""
    if all(math.isnan(m) for m in margins.values()):
        return [f"{what}: no CI at any test (one run on a side)"]
    failed = [
        f"{test} (no CI)" if math.isnan(margin) else f"{test} (by {-margin:.{digits}f})"
        for test, margin in margins.items()
        if not margin > 0
    ]
    return [f"{what} at {', '.join(failed)}"] if failed else []


def check_interval_goal(
    intervals: Intervals,
    game: str,
    method: str,
    baselines: Sequence[str],
    first: int = 100_000,
    floor: float = 0.8,
    min_seeds: int = 5,
) -> IntervalGoalCheck:
    """The goal's interval form for ``method`` on ``game`` against each of ``baselines``
    (method labels), from the test at ``first`` steps on, read from ``intervals``
    (:func:`~torchrl_saev.reporting.intervals.interval_estimates` over the method's runs
    and the baselines')."""
    scores = next((s for s in intervals.scores if (s.game, s.method) == (game, method)), None)
    if scores is None:
        raise ReportError(f"no {game} run of {method!r} among the runs")
    step0 = intervals.estimate(game, method, "0")
    if step0 is None:
        raise ReportError(f"{method}, {game}: no step-0 test; the goal needs one")
    tests = tuple(t for t, step in zip(scores.tests, scores.steps, strict=True) if step >= first)
    if not tests:
        raise ReportError(f"{method}, {game}: no test at or after {format_steps(first)} steps")
    against = []
    for baseline in baselines:
        iqm_margin, improvement_margin = {}, {}
        for test in tests:
            mine = intervals.estimate(game, method, test)
            theirs = intervals.estimate(game, baseline, test)
            improvement = intervals.improvement(game, method, baseline, test)
            if theirs is None or improvement is None:
                raise ReportError(f"baseline {baseline!r} has no {game} test at {test}")
            iqm_margin[test] = mine.ci_low - theirs.ci_high
            improvement_margin[test] = improvement.ci_low - 0.5
        n = max(e.n for e in intervals.estimates if (e.game, e.method) == (game, baseline))
        against.append(Against(baseline, n, iqm_margin, improvement_margin))
    seeds = []
    columns = [scores.tests.index(t) for t in tests]
    for seed, row in zip(scores.seeds, scores.values[:, columns].tolist(), strict=True):
        mine = {t: v for t, v in zip(tests, row, strict=True) if not math.isnan(v)}
        if mine:  # a seed still short of `first` has nothing to keep yet
            lowest = min(mine, key=mine.__getitem__)
            last = mine[next(reversed(mine))]
            seeds.append(SeedKept(seed, lowest, mine[lowest] / step0.iqm, last / step0.iqm))
    return IntervalGoalCheck(
        game=game,
        method=method,
        n=len(scores.seeds),
        step0=step0.iqm,
        tests=tests,
        against=tuple(against),
        seeds=tuple(seeds),
        floor=floor,
        min_seeds=min_seeds,
    )


def interval_goal_table(checks: Sequence[IntervalGoalCheck]) -> list[str]:
    """Markdown: one row per method and baseline (at how many tests each interval lies
    above), one per seed of each method (its lowest and last test against its step-0 IQM),
    then each method's verdict and where it fails."""

    def above(margins: Mapping[str, float]) -> str:
        return f"{sum(m > 0 for m in margins.values())} of {len(margins)}"

    lines = [
        markdown_row(
            ["method", "game", "against", "seeds", "IQM CI above at", "P(improvement) CI > 0.5 at"]
        ),
        markdown_row(["---"] * 6),
    ]
    for c in checks:
        for a in c.against:
            span = f" tests ({c.tests[0]}-{c.tests[-1]})"
            lines.append(
                markdown_row(
                    [
                        c.method,
                        c.game,
                        a.baseline,
                        f"{c.n} vs {a.n}",
                        above(a.iqm_margin) + span,
                        above(a.improvement_margin) + span,
                    ]
                )
            )
    lines += [
        "",
        markdown_row(
            [
                "method",
                "game",
                "seed",
                "step-0 IQM",
                "lowest test / step-0 IQM",
                "last test / step-0 IQM",
            ]
        ),
        markdown_row(["---"] * 6),
    ]
    for c in checks:
        for s in c.seeds:
            lines.append(
                markdown_row(
                    [
                        c.method,
                        c.game,
                        s.seed,
                        f"{c.step0:.1f}",
                        f"{s.lowest:.2f} at {s.lowest_test} (floor {c.floor:.2f})",
                        f"{s.last:.2f}",
                    ]
                )
            )
    lines.append("")
    for c in checks:
        verdict = "met" if c.met else "missed: " + "; ".join(c.failures())
        lines.append(f"- {c.method}, {c.game}: {verdict}")
    return lines


def interval_goals(
    runs: Sequence[Path],
    baselines: Sequence[Path],
    reps: int | None = None,
    seed: int | None = None,
    first: int = 100_000,
    floor: float = 0.8,
    min_seeds: int = 5,
) -> list[IntervalGoalCheck]:
    """The goal's interval form for each method of the runs under ``runs`` against each
    method of those under ``baselines``, on each game."""
    from torchrl_saev.reporting import intervals  # rliable: the `report` extra

    mine = find_runs(runs)
    theirs = find_runs(baselines)
    labels = list(dict.fromkeys(r.method for r in theirs))
    found = intervals.interval_estimates(
        [*mine, *theirs],
        reps=intervals.DEFAULT_REPS if reps is None else reps,
        seed=intervals.DEFAULT_SEED if seed is None else seed,
        baselines=labels,
    )
    methods = dict.fromkeys((r.game, r.method) for r in mine if r.method not in labels)
    checks = []
    for game, method in methods:
        against = list(dict.fromkeys(r.method for r in theirs if r.game == game))
        checks.append(check_interval_goal(found, game, method, against, first, floor, min_seeds))
    return checks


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
    parser.add_argument(
        "--intervals",
        action="store_true",
        help="instead: the interval form (IQM and probability-of-improvement CIs over seeds)",
    )
    parser.add_argument("--reps", type=int, default=None, help="with --intervals: replications")
    parser.add_argument("--seed", type=int, default=None, help="with --intervals: its seed")
    parser.add_argument(
        "--min-seeds", type=int, default=5, help="with --intervals: seeds the goal asks for"
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    args = parser.parse_args(argv)

    def work() -> int:
        if args.intervals:
            checks = interval_goals(
                args.runs,
                args.baselines,
                args.reps,
                args.seed,
                args.first,
                args.floor,
                args.min_seeds,
            )
            print("\n".join(interval_goal_table(checks)))
            return 0
        read = seed_means if args.seed_means else curves
        baselines = read([PublishedRun(p) for p in args.baselines])
        runs = read([PublishedRun(p) for p in args.runs])
        checks = [check_goal(n, c, baselines, args.first, args.floor) for n, c in runs.items()]
        print("\n".join(goal_table(checks)))
        return 0

    return run_command("head_start_goal", work, verbose=args.verbose)


if __name__ == "__main__":
    sys.exit(main())
