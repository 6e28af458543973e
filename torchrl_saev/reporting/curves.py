"""Learning curves: mean and standard deviation over seeds, one panel per game.

The numbers (``compute_curves``) are kept apart from the drawing (``plot_curves``) so that
tests and notebooks can check what a figure shows. Figures are built without pyplot: no GUI
backend or global figure state, so the report runs headless (PNG through Agg) and leaves a
notebook's own pyplot state alone.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.runs import (
    METHOD_ORDER,
    Run,
    format_steps,
    load_run,
    method_sort_key,
)

# The paper's figures: file name -> (title, methods). A3CTB+SIL is every figure's baseline.
PAPER_FIGURES = {
    "fig1_baselines": (
        "Figure 1: baselines without pre-training",
        ("A3C", "A3CTB", "A3C+SIL", "A3CTB+SIL"),
    ),
    "fig2_pretrain_all": (
        "Figure 2: pre-training, all layers transferred, then A3CTB+SIL",
        ("A3CTB+SIL", "[SL]", "[SL+V]", "[SL+V+AE]"),
    ),
    "fig3_pretrain_no_fc": (
        "Figure 3: pre-training, transfer without fc2 and fc3, then A3CTB+SIL",
        ("A3CTB+SIL", "[SL] no fc", "[SL+V] no fc", "[SL+V+AE] no fc", "[AE]"),
    ),
}
_BASELINE = "A3CTB+SIL"


@dataclass(frozen=True)
class Curve:
    """One method's curve on one game, on the union of its seeds' step grids.

    ``mean``/``std`` (population std, ddof=0, as ``numpy.std``) at ``steps[i]`` are over the
    ``count[i]`` seeds whose data reach that step: a seed is interpolated only between its
    first and last testing score, so a run still in progress counts up to where it is.
    """

    game: str
    method: str
    steps: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    count: np.ndarray
    seeds: int


def group_runs(runs: Iterable[Run]) -> dict[tuple[str, str], list[Run]]:
    """Runs with data keyed by ``(game, method)``, games alphabetically, methods paper-ordered."""
    groups: dict[tuple[str, str], list[Run]] = {}
    for run in runs:
        if run.has_data:
            groups.setdefault((run.game, run.method), []).append(run)
    order = sorted(groups, key=lambda k: (k[0], method_sort_key(k[1])))
    return {k: sorted(groups[k], key=lambda r: r.seed) for k in order}


def interpolate(run: Run, grid: np.ndarray) -> np.ndarray:
    """The run's scores linearly interpolated at ``grid``; NaN outside the run's step range."""
    values = np.interp(grid, run.steps, run.scores)
    outside = (grid < run.steps[0]) | (grid > run.steps[-1])
    values[outside] = np.nan
    return values


def mean_curve(runs: Sequence[Run]) -> Curve:
    """Mean and std over the seeds of one ``(game, method)`` group."""
    if not runs:
        raise ValueError("mean_curve needs at least one run with data")
    grid = np.unique(np.concatenate([r.steps for r in runs]))
    values = np.stack([interpolate(r, grid) for r in runs])
    count = np.sum(~np.isnan(values), axis=0)
    # every grid point is some seed's own step, so count >= 1 and nanmean never sees all-NaN
    return Curve(
        game=runs[0].game,
        method=runs[0].method,
        steps=grid,
        mean=np.nanmean(values, axis=0),
        std=np.nanstd(values, axis=0),
        count=count,
        seeds=len(runs),
    )


def compute_curves(runs: Iterable[Run]) -> list[Curve]:
    """One curve per ``(game, method)``."""
    return [mean_curve(group) for group in group_runs(runs).values()]


def paper_figures(curves: Sequence[Curve]) -> dict[str, tuple[str, list[Curve]]]:
    """The paper's figures the curves can draw: name -> (title, the figure's curves).

    A figure is included when some method of it other than the shared baseline is present,
    so a sweep of Figure 2 alone does not also produce a Figure 1 holding only the baseline.
    """
    figures = {}
    for name, (title, methods) in PAPER_FIGURES.items():
        chosen = [c for c in curves if c.method in methods]
        if any(c.method != _BASELINE for c in chosen):
            figures[name] = (title, chosen)
    return figures


def _color(method: str) -> tuple[float, ...]:
    # A method keeps its colour across figures. tab20 pairs a dark and a light shade: the
    # first 10 indices take the dark ones (0, 2, ..., 18), later ones the light ones.
    index = method_sort_key(method)[0]
    if index == len(METHOD_ORDER):
        index += sum(map(ord, method)) % (20 - len(METHOD_ORDER))
    return matplotlib.colormaps["tab20"]((2 * index) % 20 + (2 * index) // 20)


# Line styles of the methods beyond the paper that extend one paper method, in turn.
_VARIANT_STYLES = ("--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)))


def line_styles(methods: Iterable[str]) -> dict[str, tuple[tuple[float, ...], object]]:
    """Each method's ``(colour, line style)`` in one figure.

    A paper method is a solid line in its own colour. A method beyond the paper, named
    ``"<paper method> + <options>"`` (``method_label``'s ``head_start``), takes its paper
    method's colour and a broken line, one style per such method of that paper method in
    sorted order: a hashed colour of its own came out as a near shade of another method's.
    """
    styles: dict[str, tuple[tuple[float, ...], object]] = {}
    variants: dict[str, int] = {}
    for method in sorted(set(methods), key=method_sort_key):
        base, plus, _ = method.partition(" + ")
        if plus and base in METHOD_ORDER:
            turn = variants.get(base, 0)
            variants[base] = turn + 1
            styles[method] = (_color(base), _VARIANT_STYLES[turn % len(_VARIANT_STYLES)])
        else:
            styles[method] = (_color(method), "-")
    return styles


#: the most lines a panel's legend sits inside it for; beyond, it goes to the panel's right
LEGEND_INSIDE_MAX = 4


def plot_curves(
    curves: Sequence[Curve], title: str | None = None, note: str | None = None
) -> Figure:
    """Testing score against training steps, one panel per game, as in the paper's figures.

    Each line is a method's mean over seeds; the band is one standard deviation. ``note``
    (e.g. the testing protocol) goes under the x-axis label. The legend sits inside each
    panel, or to its right where a panel has more than :data:`LEGEND_INSIDE_MAX` lines.
    """
    games = sorted({c.game for c in curves})
    if not games:
        raise ValueError("plot_curves needs at least one curve")
    styles = line_styles(c.method for c in curves)
    per_panel = max(sum(c.game == game for c in curves) for game in games)
    # more lines than this and "best" has no free corner: the legend would hide a curve
    legend_beside = per_panel > LEGEND_INSIDE_MAX
    fig = Figure(figsize=((9.5 if legend_beside else 6) * len(games), 4.2), layout="tight")
    axes = fig.subplots(1, len(games), squeeze=False)
    for ax, game in zip(axes[0], games, strict=True):
        for curve in (c for c in curves if c.game == game):
            color, linestyle = styles[curve.method]
            # markers: a run with one testing score so far is a point, not an invisible line
            ax.plot(
                curve.steps,
                curve.mean,
                color=color,
                linestyle=linestyle,
                marker="o",
                markersize=3,
                label=f"{curve.method} (n={curve.seeds})",
            )
            ax.fill_between(
                curve.steps, curve.mean - curve.std, curve.mean + curve.std, color=color, alpha=0.2
            )
        ax.set_title(game)
        ax.set_xlabel("training steps" + (f"\n{note}" if note else ""))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: format_steps(x)))
        ax.set_ylabel("testing score")
        ax.grid(alpha=0.3)
        if legend_beside:
            ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
        else:
            ax.legend(loc="best", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def save_figure(fig: Figure, out_dir: Path, name: str = "curves", svg: bool = False) -> list[Path]:
    """Writes ``<name>.png`` (and ``<name>.svg``) into ``out_dir``; returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.png"] + ([out_dir / f"{name}.svg"] if svg else [])
    for path in paths:
        fig.savefig(path, dpi=120)
    return paths


def plot_run_scores(run_dir: RunDir) -> Path:
    """Redraws ``<run_dir>/scores.png``: the run's testing score so far, as ``report``
    draws it; the trainer's default ``on_scores`` callback."""
    curves = compute_curves([load_run(run_dir.path)])
    fig = plot_curves(curves, title=str(run_dir.path.name))
    fig.savefig(run_dir.scores_figure, dpi=120)
    return run_dir.scores_figure
