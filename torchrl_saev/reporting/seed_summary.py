"""The committed runs of one game and method read together: their seeds' scores at a test
and each seed's mean over the tests from 100k, as the results page's tables print them.

A test is matched by its step as the tables print it (``100k`` for 100,160). The runs are
:func:`~torchrl_saev.reporting.results_page.study_runs`.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass

from torchrl_saev.reporting.results_page import PublishedRun
from torchrl_saev.reporting.runs import format_steps, markdown_row

#: the tests the seed table prints, and where a run's mean over the tests starts
SHOWN_TESTS = ("0", "100k", "500k", "1M")
MEAN_FROM = 100_000


@dataclass(frozen=True)
class MethodRuns:
    """The runs (seeds) of one method on one game."""

    game: str
    method: str
    runs: tuple[PublishedRun, ...]

    @property
    def seeds(self) -> int:
        return len(self.runs)

    @property
    def pretrained(self) -> bool:
        return self.runs[0].pretrained

    def at(self, test: str) -> list[float]:
        """Each seed's score at ``test`` (``"100k"``), the seeds that have one."""
        return [s for r in self.runs for step, s in r.scores.items() if format_steps(step) == test]

    def means(self, first: int = MEAN_FROM) -> list[float]:
        """Each seed's mean over its tests from ``first`` agent steps on."""
        return [
            statistics.fmean(s for step, s in r.scores.items() if step >= first) for r in self.runs
        ]


def by_method(runs: Sequence[PublishedRun]) -> list[MethodRuns]:
    """``runs`` grouped by game and method, in the order of their first run."""
    groups: dict[tuple[str, str], list[PublishedRun]] = {}
    for run in runs:
        groups.setdefault((run.game, run.method), []).append(run)
    return [MethodRuns(game, method, tuple(g)) for (game, method), g in groups.items()]


def find_method(groups: Sequence[MethodRuns], game: str, method: str) -> MethodRuns:
    for group in groups:
        if (group.game, group.method) == (game, method):
            return group
    known = ", ".join(sorted({g.method for g in groups if g.game == game}))
    raise KeyError(f"no committed {game} run of the method {method!r} (there are: {known})")


def cell(values: Sequence[float], digits: int = 0) -> str:
    """One seed's score, or the seeds' mean with their range."""
    if not values:
        return ""
    mean = f"{statistics.fmean(values):,.{digits}f}"
    if len(values) == 1:
        return mean
    return f"{mean} ({min(values):,.{digits}f} to {max(values):,.{digits}f})"


def seed_table(groups: Sequence[MethodRuns], game: str, digits: int = 0) -> list[str]:
    """Per method of ``game``: its seed count, the seeds' mean (range) at the shown tests and
    over each seed's tests from 100k."""
    last = format_steps(max(max(r.scores) for g in groups if g.game == game for r in g.runs))
    span = f"mean {format_steps(MEAN_FROM)}-{last}"
    lines = [
        markdown_row(["method", "seeds", *SHOWN_TESTS, span]),
        markdown_row(["---"] * (len(SHOWN_TESTS) + 3)),
    ]
    for g in (g for g in groups if g.game == game):
        cells = [cell(g.at(t), digits) for t in SHOWN_TESTS]
        lines.append(markdown_row([g.method, g.seeds, *cells, cell(g.means(), digits)]))
    return lines
