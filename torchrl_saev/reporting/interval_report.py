"""The interval report's files (:mod:`~torchrl_saev.reporting.intervals`): ``stats.csv``,
``probability_of_improvement.csv`` and ``intervals.md`` (both as markdown tables), and
their figures: ``iqm_curves.png`` (every game), ``iqm_<game>.png`` (one per game), the
paper's figures whose methods are present (``<figure>_iqm.png``), ``iqm_intervals.png``,
``probability_of_improvement.png`` and ``performance_profile.png`` (at the last test).

``python -m torchrl_saev.report --intervals <runs>`` writes them for any runs, and
``python -m torchrl_saev.reporting.pages docs/results`` for the published ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from torchrl_saev.reporting import interval_figures as figures
from torchrl_saev.reporting import intervals
from torchrl_saev.reporting.curves import PAPER_FIGURES, save_figure
from torchrl_saev.reporting.intervals import BASELINES, Intervals

#: the report's tables, in the order :func:`write_tables` returns them
TABLES = ("stats.csv", "probability_of_improvement.csv", "intervals.md")


@dataclass(frozen=True)
class IntervalOutputs:
    tables: list[Path]  # TABLES, in that order
    figures: list[Path]


def write_tables(found: Intervals, out: Path, reps: int, seed: int) -> list[Path]:
    """:data:`TABLES` of ``found`` (estimated with ``reps`` replications and ``seed``) in
    ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stats, improvements, markdown = (out / name for name in TABLES)
    markdown.write_text(
        "\n".join(
            [
                f"IQM [95% CI] over seeds ({reps:,} bootstrap replications, seed {seed})",
                "",
                *intervals.estimate_table(found),
                "",
                "Probability of improvement [95% CI]",
                "",
                *intervals.improvement_table(found),
            ]
        )
        + "\n"
    )
    return [
        intervals.write_estimates(found.estimates, stats),
        intervals.write_improvements(found.improvements, improvements),
        markdown,
    ]


def write_figures(
    found: Intervals,
    out: Path,
    note: str,
    seed: int,
    svg: bool,
    game_methods: Sequence[str] | None = None,
) -> list[Path]:
    """The report's figures of ``found`` in ``out``; ``note`` (the testing protocol) goes
    under the curves' x-axis; ``game_methods``: the methods of the one-game figures (every
    method when ``None``)."""
    made = save_figure(figures.plot_iqm_curves(found, note=note), out, "iqm_curves", svg)
    for game in dict.fromkeys(s.game for s in found.scores):
        fig = figures.plot_iqm_curves(found, game_methods, note=note, games=[game])
        made += save_figure(fig, out, f"iqm_{game}", svg)
    for name, (title, methods) in PAPER_FIGURES.items():
        # as report's figures: drawn when a method beside the shared baseline is present
        if any(s.method in methods and s.method not in BASELINES for s in found.scores):
            fig = figures.plot_iqm_curves(found, methods, title=title, note=note)
            made += save_figure(fig, out, f"{name}_iqm", svg)
    last = found.last_test()
    made += save_figure(figures.plot_iqm_intervals(found, (last,)), out, "iqm_intervals", svg)
    if found.improvements:
        fig = figures.plot_improvement(found, (last,))
        made += save_figure(fig, out, "probability_of_improvement", svg)
    profiles = intervals.performance_profiles(found.scores, last, seed=seed)
    made += save_figure(figures.plot_profiles(profiles), out, "performance_profile", svg)
    return made


def write_interval_report(
    found: Intervals,
    out: Path,
    note: str,
    reps: int,
    seed: int,
    svg: bool = False,
    game_methods: Sequence[str] | None = None,
) -> IntervalOutputs:
    """Every file of the report (see the module's doc) in ``out``; ``game_methods`` as
    :func:`write_figures` takes it."""
    return IntervalOutputs(
        tables=write_tables(found, out, reps, seed),
        figures=write_figures(found, out, note, seed, svg, game_methods),
    )
