"""Figures of the interval estimates (:mod:`~torchrl_saev.reporting.intervals`): IQM curves
with their 95% CI bands, the probability of improvement and the IQM at chosen tests as
intervals, and the performance profile. Like :mod:`~torchrl_saev.reporting.curves` they are
built without pyplot, and a method keeps its colour and line style from those figures.

An estimate over one run has no CI: it is drawn as a point (or a line) without a band or
bar, and its legend entry or label says ``n=1``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from torchrl_saev.reporting.curves import LEGEND_INSIDE_MAX, line_styles
from torchrl_saev.reporting.intervals import Intervals, Profile
from torchrl_saev.reporting.runs import format_steps


def _panels(
    rows: int, columns: int, width: float, height: float, labels: float = 0.0
) -> tuple[Figure, np.ndarray]:
    """A grid of panels ``width`` x ``height`` inches each, ``labels`` inches beside them
    for the first column's row labels."""
    fig = Figure(figsize=(labels + width * columns, height * rows), layout="constrained")
    return fig, fig.subplots(rows, columns, squeeze=False)


def _legend(ax: Axes, lines: int) -> None:
    if lines > LEGEND_INSIDE_MAX:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    else:
        ax.legend(loc="best", fontsize="small")


def _line_panels(items: Sequence, games: Sequence[str]) -> tuple[Figure, np.ndarray, dict]:
    """One panel per game of ``games`` for ``items`` (each with a ``game`` and a
    ``method``), wide enough for the legend beside the busiest, and the methods' styles."""
    most = max(sum(i.game == g for i in items) for g in games)
    fig, axes = _panels(1, len(games), 9.5 if most > LEGEND_INSIDE_MAX else 6, 4.2)
    return fig, axes, line_styles(i.method for i in items)


def _banded_line(
    ax: Axes,
    style: tuple,
    x: np.ndarray,
    y: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    label: str,
    **line: object,
) -> None:
    """A line with its CI band in the method's ``(color, linestyle)``; a NaN band (one run)
    draws nothing."""
    color, linestyle = style
    ax.plot(x, y, color=color, linestyle=linestyle, label=label, **line)
    ax.fill_between(x, low, high, color=color, alpha=0.2)


def plot_iqm_curves(
    intervals: Intervals,
    methods: Sequence[str] | None = None,
    title: str | None = None,
    note: str | None = None,
    games: Sequence[str] | None = None,
) -> Figure:
    """IQM over seeds against training steps with its 95% CI band, one panel per game of
    ``games``, for ``methods`` (every game or method when ``None``); ``note`` goes under
    the x-axis label."""
    scores = [
        s
        for s in intervals.scores
        if (methods is None or s.method in methods) and (games is None or s.game in games)
    ]
    games = list(dict.fromkeys(s.game for s in scores))
    if not games:
        raise ValueError("plot_iqm_curves: none of the methods has a run")
    fig, axes, styles = _line_panels(scores, games)
    for ax, game in zip(axes[0], games, strict=True):
        for s in (s for s in scores if s.game == game):
            found = [intervals.estimate(game, s.method, t) for t in s.tests]
            rows = [(x, e) for x, e in zip(s.steps, found, strict=True) if e]
            steps = np.array([x for x, _ in rows])
            iqm, low, high = (
                np.array([getattr(e, k) for _, e in rows]) for k in ("iqm", "ci_low", "ci_high")
            )
            label = f"{s.method} (n={len(s.seeds)})"
            _banded_line(
                ax, styles[s.method], steps, iqm, low, high, label, marker="o", markersize=3
            )
        ax.set_title(game)
        ax.set_xlabel("training steps" + (f"\n{note}" if note else ""))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: format_steps(x)))
        ax.set_ylabel("IQM of the testing score over seeds (95% CI)")
        ax.grid(alpha=0.3)
        _legend(ax, sum(s.game == game for s in scores))
    if title:
        fig.suptitle(title)
    return fig


def _interval_rows(
    axes: Sequence[Axes],
    labels: list[str],
    columns: list[list[tuple[float, float, float] | None]],
    colors: list,
) -> None:
    """One horizontal interval per label, top to bottom, in each of ``axes`` (one column of
    values each, None where there is none); a NaN CI is a point alone. The labels are
    written beside the first panel only: every panel of a row has the same rows."""
    for k, (ax, values) in enumerate(zip(axes, columns, strict=True)):
        for y, (found, color) in enumerate(zip(values, colors, strict=True)):
            if found is None:
                continue
            value, low, high = found
            if not np.isnan(low):
                ax.plot(
                    [low, high],
                    [y, y],
                    color=color,
                    linewidth=6,
                    alpha=0.5,
                    solid_capstyle="butt",
                )
            ax.plot([value], [y], marker="|", markersize=14, color="black")
        ax.set_yticks(range(len(labels)), labels if k == 0 else [], fontsize="small")
        ax.set_ylim(len(labels) - 0.5, -0.5)
        ax.grid(axis="x", alpha=0.3)


def _title(game: str, step: str, window: str) -> str:
    return f"{game}: mean over {step}" if step == window else f"{game}: {step}"


def plot_iqm_intervals(intervals: Intervals, steps: Sequence[str] = ("1M",)) -> Figure:
    """The IQM with its 95% CI of every method, one panel per game and per test of
    ``steps`` and one for the runs' window means (rliable's interval estimates plot)."""
    columns = [*steps, intervals.window]
    games = list(dict.fromkeys(s.game for s in intervals.scores))
    styles = line_styles(s.method for s in intervals.scores)
    most = max(sum(s.game == g for s in intervals.scores) for g in games)
    fig, axes = _panels(len(games), len(columns), 4, 1.0 + 0.45 * most, labels=4)
    for row, game in zip(axes, games, strict=True):
        mine = [s for s in intervals.scores if s.game == game]
        values = []
        for step in columns:
            found = [intervals.estimate(game, s.method, step) for s in mine]
            values.append([(e.iqm, e.ci_low, e.ci_high) if e else None for e in found])
        _interval_rows(
            row,
            [f"{s.method} (n={len(s.seeds)})" for s in mine],
            values,
            [styles[s.method][0] for s in mine],
        )
        for ax, step in zip(row, columns, strict=True):
            ax.set_title(_title(game, step, intervals.window), fontsize="medium")
            ax.set_xlabel("IQM of the testing score over seeds")
    return fig


def plot_improvement(intervals: Intervals, steps: Sequence[str] = ("1M",)) -> Figure:
    """The probability of improvement of each method over each baseline with its 95% CI,
    one panel per game and per test of ``steps`` and one for the runs' window means; the
    line at 0.5 is "neither is better"."""
    columns = [*steps, intervals.window]
    games = list(dict.fromkeys(i.game for i in intervals.improvements))
    if not games:
        raise ValueError("plot_improvement: no method has a baseline to compare with")
    styles = line_styles(s.method for s in intervals.scores)
    seeds = {(s.game, s.method): len(s.seeds) for s in intervals.scores}
    pairs = {
        g: list(
            dict.fromkeys((i.method, i.baseline) for i in intervals.improvements if i.game == g)
        )
        for g in games
    }
    most = max(len(p) for p in pairs.values())
    fig, axes = _panels(len(games), len(columns), 4, 1.0 + 0.4 * most, labels=5.5)
    for row, game in zip(axes, games, strict=True):
        values = []
        for step in columns:
            found = [intervals.improvement(game, m, b, step) for m, b in pairs[game]]
            values.append([(i.probability, i.ci_low, i.ci_high) if i else None for i in found])
        _interval_rows(
            row,
            [f"{m} over {b} ({seeds[game, m]} vs {seeds[game, b]})" for m, b in pairs[game]],
            values,
            [styles[m][0] for m, _ in pairs[game]],
        )
        for ax, step in zip(row, columns, strict=True):
            ax.axvline(0.5, color="gray", linestyle="--", linewidth=1)
            ax.set_xlim(-0.02, 1.02)
            ax.set_title(_title(game, step, intervals.window), fontsize="medium")
            ax.set_xlabel("P(a run of X scores above a run of Y)")
    return fig


def plot_profiles(profiles: Sequence[Profile]) -> Figure:
    """Each method's performance profile (the fraction of its runs above each score) with
    its 95% CI band, one panel per game."""
    games = list(dict.fromkeys(p.game for p in profiles))
    if not games:
        raise ValueError("plot_profiles needs at least one profile")
    fig, axes, styles = _line_panels(profiles, games)
    for ax, game in zip(axes[0], games, strict=True):
        for p in (p for p in profiles if p.game == game):
            label = f"{p.method} (n={p.n})"
            _banded_line(ax, styles[p.method], p.thresholds, p.fraction, p.ci_low, p.ci_high, label)
        ax.set_title(f"{game}: score distribution at {profiles[0].step}")
        ax.set_xlabel("testing score")
        ax.set_ylabel("fraction of runs with score > x")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        _legend(ax, sum(p.game == game for p in profiles))
    return fig
