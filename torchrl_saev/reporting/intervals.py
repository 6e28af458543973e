"""Interval estimates over seeds, as the field reports few-run deep RL (Agarwal et al.,
"Deep RL at the Edge of the Statistical Precipice", NeurIPS 2021, and its library rliable).

Per method and game: the interquartile mean (IQM) over seeds at each test, and over each
run's mean of its tests ``100k``-``1M``, with its 95% stratified bootstrap confidence
interval (CI); the probability of improvement of each method over each baseline (that a
run of the method scores above a run of the baseline, ties counting half), with its CI;
the performance profile (the fraction of runs scoring above each threshold) at a test.

A test is matched by its step as the tables print it (``100k`` for 100,160), and each test
is a stratum of rliable's bootstrap: its runs are resampled on their own. The IQM is
rliable's (SciPy's 25% trimmed mean): ``int(n / 4)`` runs are cut from each end, so over 2
or 3 seeds it is the plain mean, over 4 the mean of the middle 2 and over 5 of the middle 3.

One run gives no interval: its bootstrap resamples that run alone, and the "interval" would
be the point itself, which reads as certainty. Where a method (or either side of a
comparison) has one seed, the estimate is given and its CI is NaN: an empty cell in the
CSV files, ``no CI`` in the tables.
"""

from __future__ import annotations

import contextlib
import csv
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from torchrl_saev.reporting.curves import group_runs
from torchrl_saev.reporting.runs import ReportError, Run, format_steps, markdown_row

EXTRA_HINT = "pip install 'torchrl_saev[report]'"


class IntervalsUnavailable(ReportError, ImportError):
    """rliable, the ``report`` extra, is missing or cannot run here; the message names the
    extra (a :class:`ReportError`: the commands print it as one line, exit 2)."""


try:
    from rliable import library
except (ImportError, TypeError) as err:  # arch 7, rliable's bootstrap, fails on pandas 3
    raise IntervalsUnavailable(
        f"interval estimates need rliable 1.2.0 and pandas < 3 ({err}): {EXTRA_HINT}"
    ) from None

#: the baselines every other method is compared with, by their method labels
BASELINES = ("A3CTB+SIL", "A3CTB+SIL, demos in D")
#: bootstrap replications: rliable's default. Each method's tests are one bootstrap call
#: (about 1 s at 50,000 on one core); the page's whole set of estimates takes seconds.
DEFAULT_REPS = 50_000
#: the performance profile's replications: rliable's default for profiles
PROFILE_REPS = 2_000
DEFAULT_SEED = 0
CONFIDENCE = 0.95
#: the tests each run's mean is taken over, from the first to the last (as printed)
WINDOW = (100_000, 1_000_000)


@dataclass(frozen=True)
class SeedScores:
    """One method's testing scores on one game: ``values[i, j]`` is seed ``seeds[i]``'s
    score at test ``tests[j]`` (NaN where that seed has no such test); ``steps[j]`` is the
    earliest agent step of the runs' test ``tests[j]``."""

    game: str
    method: str
    seeds: tuple[int, ...]
    tests: tuple[str, ...]
    steps: np.ndarray
    values: np.ndarray

    def column(self, test: str) -> np.ndarray:
        """The seeds' scores at ``test`` (NaN for a seed without it)."""
        return self.values[:, self.tests.index(test)]


@dataclass(frozen=True)
class Estimate:
    """One row of ``stats.csv``: the IQM over ``n`` runs of ``method`` on ``game`` at the
    test ``step`` (or over each run's mean of the window's tests), with its CI."""

    game: str
    method: str
    step: str
    n: int
    iqm: float
    ci_low: float
    ci_high: float


@dataclass(frozen=True)
class Improvement:
    """The probability that a run of ``method`` scores above a run of ``baseline`` at the
    test ``step`` (``n`` runs against ``n_baseline``), with its CI."""

    game: str
    method: str
    baseline: str
    step: str
    n: int
    n_baseline: int
    probability: float
    ci_low: float
    ci_high: float


@dataclass(frozen=True)
class Profile:
    """The fraction of ``method``'s ``n`` runs scoring above each of ``thresholds`` at the
    test ``step``, with its CI (NaN with one run)."""

    game: str
    method: str
    step: str
    n: int
    thresholds: np.ndarray
    fraction: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray


@dataclass(frozen=True)
class Intervals:
    """Every estimate of a set of runs (:func:`interval_estimates`)."""

    scores: list[SeedScores]
    estimates: list[Estimate]
    improvements: list[Improvement]
    window: str

    def last_test(self) -> str:
        """The latest test of any run (``"1M"``)."""
        return max(
            ((t, x) for s in self.scores for t, x in zip(s.tests, s.steps, strict=True)),
            key=lambda test: test[1],
        )[0]

    def estimate(self, game: str, method: str, step: str) -> Estimate | None:
        return next(
            (e for e in self.estimates if (e.game, e.method, e.step) == (game, method, step)),
            None,
        )

    def improvement(self, game: str, method: str, baseline: str, step: str) -> Improvement | None:
        key = (game, method, baseline, step)
        return next(
            (i for i in self.improvements if (i.game, i.method, i.baseline, i.step) == key), None
        )


def window_label(window: tuple[int, int] = WINDOW) -> str:
    """``"100k-1M"``: the name of the row of each run's mean over the window's tests."""
    return f"{format_steps(window[0])}-{format_steps(window[1])}"


def seed_scores(runs: Iterable[Run]) -> list[SeedScores]:
    """Each ``(game, method)``'s runs as a seeds x tests array (games alphabetically,
    methods in the paper's order)."""
    table = []
    for (game, method), group in group_runs(runs).items():
        first: dict[str, int] = {}
        for run in group:
            for step in run.steps.tolist():
                label = format_steps(step)
                first[label] = min(step, first.get(label, step))
        tests = sorted(first, key=first.__getitem__)
        values = np.full((len(group), len(tests)), np.nan)
        for i, run in enumerate(group):
            for step, score in zip(run.steps.tolist(), run.scores.tolist(), strict=True):
                values[i, tests.index(format_steps(step))] = score
        table.append(
            SeedScores(
                game=game,
                method=method,
                seeds=tuple(r.seed for r in group),
                tests=tuple(tests),
                steps=np.array([first[t] for t in tests]),
                values=values,
            )
        )
    return table


def window_means(scores: SeedScores, window: tuple[int, int] = WINDOW) -> np.ndarray:
    """Each seed's mean over its tests from ``window[0]`` steps to the test printed as
    ``window[1]``; NaN for a seed without one of them (all NaN if no run has the last)."""
    last = format_steps(window[1])
    if last not in scores.tests:
        return np.full(len(scores.seeds), np.nan)
    inside = (scores.steps >= window[0]) & (
        np.arange(len(scores.tests)) <= scores.tests.index(last)
    )
    return scores.values[:, inside].mean(axis=1)


def iqm(scores: np.ndarray) -> np.ndarray:
    """rliable's IQM (``metrics.aggregate_iqm``, SciPy's ``trim_mean(..., 0.25)``) of each
    column of ``scores`` [runs, tests]: sorting once for all columns is about ten times
    faster than ``trim_mean`` per column, which is what 50,000 replications need."""
    n = scores.shape[0]
    cut = int(0.25 * n)
    return np.sort(scores, axis=0)[cut : n - cut].mean(axis=0)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """rliable's probability of improvement (``metrics.probability_of_improvement``, the
    Mann-Whitney U over ``n_x * n_y``) of each column of ``x`` [runs, tests] over the same
    column of ``y``: P(X > Y) + P(X = Y) / 2 over every pair of runs."""
    diff = x[:, None] - y[None]
    return np.mean((diff > 0) + 0.5 * (diff == 0), axis=(0, 1))


@contextlib.contextmanager
def seeded(seed: int) -> Iterator[None]:
    """NumPy's global generator seeded with ``seed``, and put back after.

    rliable 1.2.0 draws its resamples with ``np.random.choice`` (``StratifiedBootstrap.
    update_indices``) whatever ``random_state`` it is given, so the global generator is
    what makes an interval reproducible to the digit.
    """
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def bootstrap(
    data: np.ndarray | list[np.ndarray], func: Callable[..., np.ndarray], reps: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """rliable's point estimate of ``func`` over ``data`` (an array [runs, tests], or a
    list of such arrays, each resampled on its own) and its percentile CI, each test a
    stratum: ``(point, low, high)``, one value per test."""
    with seeded(seed):
        point, ci = library.get_interval_estimates(
            {"x": data}, func, reps=reps, confidence_interval_size=CONFIDENCE
        )
    return np.asarray(point["x"]), ci["x"][0], ci["x"][1]


def _by_runs(*masks: np.ndarray) -> dict[tuple, list[int]]:
    """The columns grouped by which runs (rows) have them: one array per bootstrap."""
    groups: dict[tuple, list[int]] = {}
    for j in range(masks[0].shape[1]):
        groups.setdefault(tuple(tuple(m[:, j]) for m in masks), []).append(j)
    return groups


def _columns(scores: SeedScores, window: tuple[int, int]) -> tuple[list[str], np.ndarray]:
    return [*scores.tests, window_label(window)], np.column_stack(
        [scores.values, window_means(scores, window)]
    )


def _nan_bounds(count: int) -> tuple[np.ndarray, np.ndarray]:
    return np.full(count, np.nan), np.full(count, np.nan)


def iqm_estimates(
    scores: SeedScores,
    reps: int = DEFAULT_REPS,
    seed: int = DEFAULT_SEED,
    window: tuple[int, int] = WINDOW,
) -> list[Estimate]:
    """The IQM with its CI at each of ``scores``' tests and over each run's window mean,
    over the seeds that have it (a test no seed has is left out)."""
    labels, values = _columns(scores, window)
    rows: dict[int, Estimate] = {}
    for (mask,), cols in _by_runs(~np.isnan(values)).items():
        rows_of = np.array(mask)
        n = int(rows_of.sum())
        if n == 0:
            continue
        data = values[rows_of][:, cols]
        if n == 1:
            point, (low, high) = data[0], _nan_bounds(len(cols))
        else:
            point, low, high = bootstrap(data, iqm, reps, seed)
        for k, j in enumerate(cols):
            rows[j] = Estimate(
                scores.game,
                scores.method,
                labels[j],
                n,
                float(point[k]),
                float(low[k]),
                float(high[k]),
            )
    return [rows[j] for j in sorted(rows)]


def improvement_estimates(
    method: SeedScores,
    baseline: SeedScores,
    reps: int = DEFAULT_REPS,
    seed: int = DEFAULT_SEED,
    window: tuple[int, int] = WINDOW,
) -> list[Improvement]:
    """The probability of improvement of ``method`` over ``baseline`` with its CI (each
    side's runs resampled on their own) at each test both have, and over the runs' window
    means; the CI needs two runs on each side."""
    labels, x = _columns(method, window)
    y_labels, y_all = _columns(baseline, window)
    shared = [label for label in labels if label in y_labels]
    x = x[:, [labels.index(t) for t in shared]]
    y = y_all[:, [y_labels.index(t) for t in shared]]
    rows: dict[int, Improvement] = {}
    for (mask_x, mask_y), cols in _by_runs(~np.isnan(x), ~np.isnan(y)).items():
        rx, ry = np.array(mask_x), np.array(mask_y)
        n_x, n_y = int(rx.sum()), int(ry.sum())
        if n_x == 0 or n_y == 0:
            continue
        data = [x[rx][:, cols], y[ry][:, cols]]
        if min(n_x, n_y) == 1:
            point, (low, high) = probability_of_improvement(*data), _nan_bounds(len(cols))
        else:
            point, low, high = bootstrap(data, probability_of_improvement, reps, seed)
        for k, j in enumerate(cols):
            rows[j] = Improvement(
                method.game,
                method.method,
                baseline.method,
                shared[j],
                n_x,
                n_y,
                float(point[k]),
                float(low[k]),
                float(high[k]),
            )
    return [rows[j] for j in sorted(rows)]


def interval_estimates(
    runs: Iterable[Run],
    reps: int = DEFAULT_REPS,
    seed: int = DEFAULT_SEED,
    baselines: Sequence[str] = BASELINES,
    window: tuple[int, int] = WINDOW,
) -> Intervals:
    """Every method's IQM estimates, and the probability of improvement of every method
    over each of ``baselines`` (method labels) on the same game. Each bootstrap is seeded
    with ``seed``, so an estimate does not depend on which other methods are present."""
    scores = seed_scores(runs)
    if not scores:
        raise ReportError("no run with a testing score to estimate intervals from")
    estimates = [e for s in scores for e in iqm_estimates(s, reps, seed, window)]
    improvements = [
        i
        for s in scores
        for base in scores
        if base.method in baselines and base.game == s.game and base.method != s.method
        for i in improvement_estimates(s, base, reps, seed, window)
    ]
    return Intervals(scores, estimates, improvements, window_label(window))


def score_distribution(scores: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """rliable's score distribution (``library.score_distributions``): the fraction of
    ``scores`` [runs, tasks] above each of ``thresholds``, in one comparison rather than
    rliable's Python loop over the thresholds (ten times faster at 101 thresholds)."""
    return np.mean(scores[..., None] > thresholds, axis=tuple(range(scores.ndim)))


def performance_profiles(
    scores: Sequence[SeedScores],
    step: str = "1M",
    reps: int = PROFILE_REPS,
    seed: int = DEFAULT_SEED,
    points: int = 101,
) -> list[Profile]:
    """Each method's score distribution at the test ``step`` (rliable's
    ``create_performance_profile``) on ``points`` thresholds spanning its game's scores
    there; methods without the test are left out."""
    profiles = []
    for game in dict.fromkeys(s.game for s in scores):
        columns = {
            s.method: s.column(step)[~np.isnan(s.column(step))]
            for s in scores
            if s.game == game and step in s.tests
        }
        columns = {m: c for m, c in columns.items() if c.size}
        if not columns:
            continue
        every = np.concatenate(list(columns.values()))
        thresholds = np.linspace(every.min(), every.max(), points)
        for method, column in columns.items():
            with seeded(seed):
                fraction, ci = library.create_performance_profile(
                    {method: column[:, None]},
                    thresholds,
                    custom_profile_func=score_distribution,
                    reps=reps,
                    confidence_interval_size=CONFIDENCE,
                )
            low, high = ci[method] if column.size > 1 else _nan_bounds(points)
            profiles.append(
                Profile(game, method, step, column.size, thresholds, fraction[method], low, high)
            )
    return profiles


def _number(value: float, digits: int) -> str:
    return "" if np.isnan(value) else f"{value:.{digits}f}"


def write_estimates(estimates: Sequence[Estimate], path: Path) -> Path:
    """``stats.csv``: ``method,game,step,n,iqm,ci_low,ci_high`` (an empty CI: one run)."""
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["method", "game", "step", "n", "iqm", "ci_low", "ci_high"])
        for e in estimates:
            cells = (_number(v, 3) for v in (e.iqm, e.ci_low, e.ci_high))
            out.writerow([e.method, e.game, e.step, e.n, *cells])
    return path


def write_improvements(improvements: Sequence[Improvement], path: Path) -> Path:
    """``probability_of_improvement.csv``: ``method,baseline,game,step,n,n_baseline,
    probability,ci_low,ci_high`` (an empty CI: one run on a side)."""
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(
            [
                "method",
                "baseline",
                "game",
                "step",
                "n",
                "n_baseline",
                "probability",
                "ci_low",
                "ci_high",
            ]
        )
        for i in improvements:
            cells = (_number(v, 4) for v in (i.probability, i.ci_low, i.ci_high))
            out.writerow([i.method, i.baseline, i.game, i.step, i.n, i.n_baseline, *cells])
    return path


def format_interval(value: float, low: float, high: float, digits: int) -> str:
    """``"742.1 [655.0, 861.3]"`` (``digits=1``), or ``"742.1 (no CI)"`` where the CI is NaN."""
    if np.isnan(low):
        return f"{value:.{digits}f} (no CI)"
    return f"{value:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def _cell(value: float, low: float, high: float, digits: int, n: int, seeds: int) -> str:
    text = format_interval(value, low, high, digits)
    return text if n == seeds else f"{text} (n={n})"


def estimate_table(
    intervals: Intervals, steps: Sequence[str] = ("100k", "500k", "1M")
) -> list[str]:
    """Markdown: IQM [95% CI] of every method at ``steps`` and over its runs' window means,
    one row per game and method; a cell over fewer seeds than the row says its ``n``."""
    columns = [*steps, intervals.window]
    lines = [
        markdown_row(["game", "method", "seeds", *columns]),
        markdown_row(["---"] * (len(columns) + 3)),
    ]
    for s in intervals.scores:
        found = [intervals.estimate(s.game, s.method, step) for step in columns]
        seeds = max((e.n for e in found if e), default=0)
        cells = [_cell(e.iqm, e.ci_low, e.ci_high, 1, e.n, seeds) if e else "" for e in found]
        lines.append(markdown_row([s.game, s.method, seeds, *cells]))
    return lines


def improvement_table(
    intervals: Intervals, steps: Sequence[str] = ("100k", "500k", "1M")
) -> list[str]:
    """Markdown: the probability of improvement [95% CI] of each method over each baseline
    at ``steps`` and over the runs' window means, one row per game, method and baseline."""
    columns = [*steps, intervals.window]
    lines = [
        markdown_row(["game", "method", "over", "seeds", *columns]),
        markdown_row(["---"] * (len(columns) + 4)),
    ]
    pairs = dict.fromkeys((i.game, i.method, i.baseline) for i in intervals.improvements)
    for game, method, baseline in pairs:
        found = [intervals.improvement(game, method, baseline, step) for step in columns]
        n = max((i.n for i in found if i), default=0)
        n_base = max((i.n_baseline for i in found if i), default=0)
        cells = [format_interval(i.probability, i.ci_low, i.ci_high, 2) if i else "" for i in found]
        lines.append(markdown_row([game, method, baseline, f"{n} vs {n_base}", *cells]))
    return lines
