"""The results table: methods compared at equal step budgets.

Per game and method: number of seeds, mean ± std over seeds (population std, ddof=0) of the
testing score at fixed step counts and at the end, the normalised area under the curve, and
the steps needed to reach a score.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from torchrl_saev.reporting.curves import group_runs
from torchrl_saev.reporting.runs import Run, format_steps


def score_at(run: Run, step: float) -> float | None:
    """The run's testing score at ``step`` (linear interpolation); None beyond its data."""
    if not run.has_data or step < run.steps[0] or step > run.steps[-1]:
        return None
    return float(np.interp(step, run.steps, run.scores))


def normalised_auc(steps: np.ndarray, scores: np.ndarray) -> float:
    """Trapezoid area under score(step) divided by the step span: the curve's average score.

    Dividing by the span makes runs of different lengths comparable; a single point's AUC is
    its score.
    """
    if steps.size == 0:
        raise ValueError("normalised_auc needs at least one point")
    if steps.size == 1:
        return float(scores[0])
    area = np.sum((scores[1:] + scores[:-1]) * np.diff(steps)) / 2.0
    return float(area / (steps[-1] - steps[0]))


def steps_to_threshold(steps: np.ndarray, scores: np.ndarray, threshold: float) -> int | None:
    """The first recorded step whose testing score is ``>= threshold``; None if never."""
    reached = np.flatnonzero(scores >= threshold)
    return int(steps[reached[0]]) if reached.size else None


@dataclass(frozen=True)
class MethodSummary:
    """Per-seed numbers of one method on one game (lists are in seed order)."""

    game: str
    method: str
    seeds: int
    at_steps: dict[int, list[float]]  # step -> scores of the seeds that reached it
    final: list[float]
    final_steps: list[int]
    auc: list[float]
    to_threshold: list[int | None]


def summarise_runs(
    runs: Iterable[Run], steps: Sequence[int] = (), threshold: float | None = None
) -> list[MethodSummary]:
    """One summary per ``(game, method)`` with data, in the paper's method order."""
    summaries = []
    for (game, method), group in group_runs(runs).items():
        at_steps = {s: [v for v in (score_at(r, s) for r in group) if v is not None] for s in steps}
        summaries.append(
            MethodSummary(
                game=game,
                method=method,
                seeds=len(group),
                at_steps=at_steps,
                final=[float(r.scores[-1]) for r in group],
                final_steps=[int(r.steps[-1]) for r in group],
                auc=[normalised_auc(r.steps, r.scores) for r in group],
                to_threshold=(
                    [steps_to_threshold(r.steps, r.scores, threshold) for r in group]
                    if threshold is not None
                    else []
                ),
            )
        )
    return summaries


def _one_decimal(value: float) -> str:
    return f"{value:.1f}"


def mean_std(
    values: Sequence[float], total: int, fmt: Callable[[float], str] = _one_decimal
) -> str:
    """``"mean ± std"`` over ``values``, with ``(k/total)`` when only ``k`` seeds have a value."""
    if not values:
        return "n/a"
    text = f"{fmt(float(np.mean(values)))} ± {fmt(float(np.std(values)))}"
    return text if len(values) == total else f"{text} ({len(values)}/{total})"


def _steps_range(values: Sequence[int]) -> str:
    low, high = min(values), max(values)
    return format_steps(low) if low == high else f"{format_steps(low)}–{format_steps(high)}"


def markdown_table(
    summaries: Sequence[MethodSummary], steps: Sequence[int] = (), threshold: float | None = None
) -> str:
    """``results.md``: one Markdown table per game."""
    header = ["method", "seeds"]
    header += [f"score @ {format_steps(s)}" for s in steps]
    header += ["final score", "final step", "AUC / step span"]
    if threshold is not None:
        header.append(f"steps to score ≥ {threshold:g}")
    lines = [
        "# Results",
        "",
        "Mean ± std over seeds (population std). `score @ N`: testing score at N agent steps,",
        "linearly interpolated between testing points, over the seeds whose runs reach N",
        "(`(k/n)` when only k of n do). AUC: trapezoid area under testing score vs. steps",
        "divided by the run's step span, i.e. the average testing score over the run.",
    ]
    if threshold is not None:
        lines.append(
            "Steps to score: first testing step with score ≥ the threshold, over the seeds "
            "that reach it."
        )
    for game in sorted({s.game for s in summaries}):
        lines += ["", f"## {game}", "", "| " + " | ".join(header) + " |"]
        lines.append("|" + "|".join("---" for _ in header) + "|")
        for s in (s for s in summaries if s.game == game):
            row = [s.method, str(s.seeds)]
            row += [mean_std(s.at_steps[step], s.seeds) for step in steps]
            row += [mean_std(s.final, s.seeds), _steps_range(s.final_steps)]
            row.append(mean_std(s.auc, s.seeds))
            if threshold is not None:
                reached = [t for t in s.to_threshold if t is not None]
                row.append(
                    mean_std(reached, s.seeds, fmt=format_steps) if reached else "not reached"
                )
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"
