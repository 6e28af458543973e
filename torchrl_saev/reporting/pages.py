"""The documentation pages' generated parts: every table of the README's first screen,
``docs/results.md``, ``docs/head_start.md`` and ``docs/results/runs.md`` is drawn from the
committed runs (``docs/results``) between two markers::

    <!-- generated: NAME -->
    ...
    <!-- end: NAME -->

and :data:`BLOCKS` names the function that draws each (NAME -> lines). The statistics are
the interval estimates over seeds (:mod:`~torchrl_saev.reporting.intervals`, rliable's
seeded bootstrap: ``pip install 'torchrl_saev[report]'``) of the runs that reached their
game's last test, and their files and figures are ``docs/results/stats``
(:mod:`~torchrl_saev.reporting.interval_report`). One command writes them and rewrites
every block; ``--check`` changes nothing (it draws no figure) and exits 1 if a table is
not today's. After collecting a run, this is all there is to run:

    python -m torchrl_saev.reporting.pages docs/results [--check]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property, partial
from pathlib import Path
from typing import TYPE_CHECKING

from torchrl_saev.cli.errors import run_command
from torchrl_saev.reporting.head_start_goal import (
    check_goal,
    check_interval_goal,
    curves,
    goal_table,
    interval_goal_table,
    seed_means,
)
from torchrl_saev.reporting.head_start_table import candidate_tables
from torchrl_saev.reporting.results_page import PublishedRun, study_runs, tables
from torchrl_saev.reporting.runs import (
    ReportError,
    find_runs,
    markdown_row,
    testing_protocol,
)

if TYPE_CHECKING:  # rliable, which the intervals need, is the `report` extra
    from torchrl_saev.reporting.intervals import Estimate, Intervals

#: the pages with generated blocks, relative to the repository root
PAGES = ("README.md", "docs/results.md", "docs/head_start.md", "docs/results/runs.md")
BLOCK = re.compile(
    r"(?P<open><!-- generated: (?P<name>[\w-]+) -->\n)(?P<body>.*?)"
    r"(?P<close><!-- end: (?P=name) -->)",
    re.DOTALL,
)


class PageData:
    """What the pages are drawn from: the runs committed under ``results`` that reached
    their game's last test, and their interval estimates (computed once, when a block or
    the stats first needs them)."""

    def __init__(self, results: Path):
        self.results = Path(results)

    @cached_property
    def study(self) -> list[PublishedRun]:
        return study_runs(self.results)

    @cached_property
    def paths(self) -> list[Path]:
        return [r.path for r in self.study]

    @cached_property
    def intervals(self) -> Intervals:
        from torchrl_saev.reporting import intervals  # rliable: the `report` extra

        return intervals.interval_estimates(find_runs(self.paths))

    def estimate(self, game: str, method: str, step: str) -> Estimate:
        found = self.intervals.estimate(game, method, step)
        if found is None:
            known = ", ".join(s.method for s in self.intervals.scores if s.game == game)
            raise ReportError(
                f"{self.results}: no committed {game} run of {method!r} with a test at {step} "
                f"(there are: {known})"
            )
        return found


@dataclass(frozen=True)
class Choice:
    """A row of the README's table of what to run."""

    game: str
    method: str  # the runs' method label
    name: str
    does: str
    command: str


#: the README's first screen: what to run, best first (the scores come from the runs)
CHOICES = (
    Choice(
        "MsPacman",
        "[SL+V], the authors' code + KL 1 to 0 over 500k",
        "`+method=sl_v_code_all_kl`",
        "the authors' code's [SL+V] pre-training, all layers, the demonstrations in D, and "
        "a KL penalty to the pre-trained policy decayed to 0 over 500k steps (kickstarting)",
        "python -m torchrl_saev.train +exp=mspacman +method=sl_v_code_all_kl "
        "pretrain.checkpoint=MsPacman_sl_v_code_s0",
    ),
    Choice(
        "MsPacman",
        "[SL] + KL 1 to 0 over 500k",
        "`+method=sl_all_kl`",
        "the same penalty after the paper's [SL] pre-training",
        "python -m torchrl_saev.train +exp=mspacman +method=sl_all_kl "
        "pretrain.checkpoint=MsPacman_sl_s0",
    ),
    Choice(
        "MsPacman",
        "[SL+V+AE]",
        "`+exp=mspacman`",
        "the paper's best: [SL+V+AE] pre-training, all layers, A3CTB+SIL, demonstrations in D",
        "python -m torchrl_saev.train +exp=mspacman pretrain.checkpoint=MsPacman_sl_v_ae_s0",
    ),
    Choice(
        "MsPacman",
        "A3CTB+SIL",
        "`+method=baseline`",
        "the paper's strongest baseline: A3CTB+SIL from scratch",
        "python -m torchrl_saev.train game=MsPacman +method=baseline",
    ),
)


def _iqm(e: Estimate, digits: int = 0) -> str:
    """``"978 [884, 1,138]"``, or the one run's score where there is one."""
    if e.n == 1:
        return f"{e.iqm:,.{digits}f}"
    return f"{e.iqm:,.{digits}f} [{e.ci_low:,.{digits}f}, {e.ci_high:,.{digits}f}]"


def choices_table(data: PageData) -> list[str]:
    """What to run: each choice's IQM [95% CI] over its seeds at 100k and 1M, and ``n``."""
    lines = [
        markdown_row(
            ["method", "what it does", "100k: IQM [95% CI]", "1M", "seeds (n)", "command"]
        ),
        markdown_row(["---"] * 6),
    ]
    for c in CHOICES:
        at = [data.estimate(c.game, c.method, step) for step in ("100k", "1M")]
        row = [c.name, c.does, *map(_iqm, at), at[-1].n, f"`{c.command}`"]
        lines.append(markdown_row(row))
    return lines


#: the tests the statistics tables print, and the first test the comparisons count
SHOWN_TESTS = ("0", "100k", "500k", "1M")
MEAN_FROM = 100_000


def stats_table(data: PageData, game: str) -> list[str]:
    """A game's methods: the IQM [95% CI] over seeds at :data:`SHOWN_TESTS` and over each
    run's mean of the tests 100k-1M, with the seed count."""
    from torchrl_saev.reporting.intervals import estimate_table

    found = data.intervals
    mine = dataclasses.replace(found, scores=[s for s in found.scores if s.game == game])
    return estimate_table(mine, SHOWN_TESTS)


#: the paper's pre-trainings whose claim the headline states, each against the baseline
HEADLINE_ROWS = ("[SL]", "[SL+V]", "[SL+V+AE]")


def _has_ci(e: Estimate) -> bool:
    return not math.isnan(e.ci_low)  # one seed has no CI


def _estimate(e: Estimate, digits: int = 1) -> str:
    """``"1095.4 [1072.3, 1129.0] (n=3)"``, or ``"997.8 (n=1)"``: one seed has no CI."""
    ci = f" [{e.ci_low:.{digits}f}, {e.ci_high:.{digits}f}]" if _has_ci(e) else ""
    return f"{e.iqm:.{digits}f}{ci} (n={e.n})"


def against_baseline(mine: Estimate, theirs: Estimate) -> str:
    """Where ``mine`` lies against ``theirs``: CI against CI where both have one, else a
    point against the other's CI, else point against point."""
    if not _has_ci(theirs):
        return "above its one run" if mine.iqm > theirs.iqm else "not above its one run"
    if not _has_ci(mine):
        if mine.iqm > theirs.ci_high:
            return "above its CI"
        return "below its CI" if mine.iqm < theirs.ci_low else "inside its CI"
    if mine.ci_low > theirs.ci_high:
        return "its CI wholly above theirs"
    if mine.ci_high < theirs.ci_low:
        return "its CI wholly below theirs"
    return "the CIs overlap"


def _claim(data: PageData, game: str, method: str, baselines: Sequence[str]) -> str:
    """A method against each of ``baselines``: the IQM [95% CI] over each seed's mean of
    the tests 100k-1M, where it lies against each baseline's, at how many of those tests
    its CI lies wholly above theirs (both with CIs), and the probability of improvement."""
    window = data.intervals.window
    mine = data.estimate(game, method, window)
    parts = []
    for baseline in baselines:
        theirs = data.estimate(game, baseline, window)
        better = data.intervals.improvement(game, method, baseline, window)
        where = against_baseline(mine, theirs)
        if _has_ci(mine) and _has_ci(theirs):
            # the window's CIs say nothing of single tests: count those apart
            per_test = _tests_above(data, game, method, baseline, ci=True)
            where += f" (at single tests: wholly above at {per_test} tests)"
        chance = f"{better.probability:.2f}"
        if better.ci_low == better.ci_low:
            chance += f" [{better.ci_low:.2f}, {better.ci_high:.2f}]"
        parts.append(f"against `{baseline}`'s {_estimate(theirs)} {where}, P(improvement) {chance}")
    return f"over the tests {window}, {_estimate(mine)}: {'; '.join(parts)}"


def headline(data: PageData, games: Sequence[str] = ("MsPacman", "Pong")) -> list[str]:
    """The study's claims as interval statements, one per claim: each of the paper's
    pre-trainings (all layers) against the A3CTB+SIL baseline, and the first of the
    README's choices (the option beyond the paper) against both baselines."""
    from torchrl_saev.reporting.intervals import BASELINES

    present = {(s.game, s.method) for s in data.intervals.scores}
    lines = [
        f"- {game}, **{method}** {_claim(data, game, method, BASELINES[:1])}."
        for game in games
        for method in HEADLINE_ROWS
        if (game, method) in present
    ]
    option = CHOICES[0]
    claim = _claim(data, option.game, option.method, BASELINES)
    return [*lines, f"- {option.game}, **{option.name}** (beyond the paper) {claim}."]


@dataclass(frozen=True)
class Claim:
    """A row of the table against the paper: what the paper says, and which of our
    methods (on ``game``) measure it against which."""

    says: str
    game: str
    methods: tuple[str, ...]
    against: str = "A3CTB+SIL"


#: the paper's claims on the first 1M steps that the study's runs measure
CLAIMS = (
    Claim(
        "MsPacman, all layers: a better initial policy than the baseline's, and above it "
        "throughout (about 8,000 at 50M steps; Figure 2)",
        "MsPacman",
        ("[SL+V]", "[SL+V+AE]"),
    ),
    Claim(
        "MsPacman: [SL] slightly above the baseline, well below [SL+V] and [SL+V+AE]",
        "MsPacman",
        ("[SL]",),
    ),
    Claim(
        "MsPacman: no fc dropped relatively against all layers (Figure 3)",
        "MsPacman",
        ("[SL+V+AE] no fc",),
        against="[SL+V+AE]",
    ),
    Claim(
        "Pong: all pre-training methods exceed the baseline, by less than on MsPacman",
        "Pong",
        ("[SL+V]", "[SL+V+AE]"),
    ),
)


def _tests_above(data: PageData, game: str, method: str, against: str, ci: bool = False) -> str:
    """At how many tests from 100k ``method``'s IQM is above ``against``'s (``ci``: the
    low end of its CI above the high end of theirs)."""
    scores = next(s for s in data.intervals.scores if (s.game, s.method) == (game, method))
    tests = [t for t, step in zip(scores.tests, scores.steps, strict=True) if step >= MEAN_FROM]

    def above(test: str) -> bool:
        mine, theirs = data.estimate(game, method, test), data.estimate(game, against, test)
        return mine.ci_low > theirs.ci_high if ci else mine.iqm > theirs.iqm

    return f"{sum(map(above, tests))} of {len(tests)}"


def paper_table(data: PageData) -> list[str]:
    """The paper's claims against ours: per method, its step-0 IQM [95% CI] over seeds, the
    tests from 100k at which its IQM is above the compared method's, and its IQM over each
    seed's mean of those tests."""
    window = data.intervals.window
    lines = [
        markdown_row(["the paper says", "method (n)", "step 0", "IQM above at", window, "against"]),
        markdown_row(["---"] * 6),
    ]
    for claim in CLAIMS:
        game, base = claim.game, claim.against
        digits = 1 if game == "Pong" else 0
        vs = (
            f"{base} (n={data.estimate(game, base, window).n}): "
            f"{_iqm(data.estimate(game, base, '0'), digits)} at step 0, "
            f"{_iqm(data.estimate(game, base, window), digits)} over {window}"
        )
        for i, method in enumerate(claim.methods):
            mean = data.estimate(game, method, window)
            row = [
                claim.says if i == 0 else "",
                f"{method} (n={mean.n})",
                _iqm(data.estimate(game, method, "0"), digits),
                _tests_above(data, game, method, base),
                _iqm(mean, digits),
                vs if i == 0 else "",
            ]
            lines.append(markdown_row(row))
    return lines


def _mspacman(runs: Sequence[PublishedRun]) -> tuple[list[PublishedRun], list[PublishedRun]]:
    """MsPacman's pre-trained runs and its baselines' runs (no pre-training)."""
    mine = [r for r in runs if r.game == "MsPacman"]
    return [r for r in mine if r.pretrained], [r for r in mine if not r.pretrained]


def goal_means(data: PageData) -> list[str]:
    """The head-start goal on each pre-trained MsPacman method's mean over its seeds,
    against each baseline method's mean over its seeds: per method, the tests at which it
    is not above them."""
    pretrained, baselines = _mspacman(data.study)
    against = seed_means(baselines)
    header = ["method, seeds' mean", "step 0", "not above the baselines at", "lowest / step 0"]
    lines = [markdown_row([*header, "last / step 0", "goal"]), markdown_row(["---"] * 6)]
    for name, curve in seed_means(pretrained).items():
        c = check_goal(name, curve, against)
        row = [
            name.replace(", MsPacman, mean of", ","),
            f"{c.step0:.0f}",
            ", ".join(s.test for s in c.shortfalls) or "none",
            f"{c.lowest / c.step0:.2f}",
            f"{c.last / c.step0:.2f}",
            "met" if c.met else "missed",
        ]
        lines.append(markdown_row(row))
    return lines


def goal_runs(data: PageData) -> list[str]:
    """The head-start goal on each candidate run that reached 1M, against every baseline
    run on its own."""
    candidates = data.results / "head_start"
    pretrained, baselines = _mspacman(data.study)
    mine = [r for r in pretrained if r.path.parent.parent == candidates]
    return goal_table([check_goal(n, c, curves(baselines)) for n, c in curves(mine).items()])


def claim_pairs() -> list[tuple[str, str, str]]:
    """``(game, method, baseline)``: the paper's pre-trainings over the baseline its claim
    names, and each option of the README's table over both baselines."""
    from torchrl_saev.reporting.intervals import BASELINES

    paper = {(c.game, m) for c in CLAIMS for m in c.methods}
    pairs = [(c.game, m, c.against) for c in CLAIMS if c.against in BASELINES for m in c.methods]
    options = [c for c in CHOICES if c.method not in BASELINES and (c.game, c.method) not in paper]
    return pairs + [(c.game, c.method, b) for c in options for b in BASELINES]


def improvements(data: PageData) -> list[str]:
    """The probability of improvement [95% CI] of each of :func:`claim_pairs`."""
    from torchrl_saev.reporting.intervals import improvement_table

    pairs = set(claim_pairs())
    found = data.intervals
    chosen = [i for i in found.improvements if (i.game, i.method, i.baseline) in pairs]
    return improvement_table(dataclasses.replace(found, improvements=chosen))


#: the seeds the goal's interval form asks of a method and of each baseline
GOAL_SEEDS = 5


def goal_intervals(data: PageData) -> list[str]:
    """The goal's interval form for the first choice of the README's table (the option)
    against both baselines."""
    from torchrl_saev.reporting.intervals import BASELINES

    option = CHOICES[0]
    check = check_interval_goal(
        data.intervals, option.game, option.method, BASELINES, min_seeds=GOAL_SEEDS
    )
    return interval_goal_table([check])


#: the study's runs the candidates' table shows beside them, cut at the candidates' last
#: test: the paper's method from the candidates' networks, and the baselines
CANDIDATE_REFERENCES = (
    "MsPacman_sl_v_ae_all_s0",
    "MsPacman_sl_all_s0",
    "MsPacman_baseline_s0",
    "MsPacman_baseline_s1",
    "MsPacman_baseline_demos_s0",
    "Pong_sl_v_all_s0",
    "Pong_baseline_s0",
)


def candidates(data: PageData) -> list[str]:
    refs = [data.results / "runs" / name for name in CANDIDATE_REFERENCES]
    return candidate_tables(data.results / "head_start", refs).rstrip("\n").splitlines()


def runs_page(data: PageData) -> list[str]:
    return tables(data.results).splitlines()


@dataclass(frozen=True)
class Planned:
    """A row of the study and how many seeds it is taken to."""

    game: str
    method: str  # the runs' method label
    seeds: int


#: the study's rows at five seeds (Pong's two at three), the field's fewest for intervals
STUDY_PLAN = (
    Planned("MsPacman", "A3CTB+SIL", 5),
    Planned("MsPacman", "A3CTB+SIL, demos in D", 5),
    Planned("MsPacman", "[SL]", 5),
    Planned("MsPacman", "[SL+V]", 5),
    Planned("MsPacman", "[SL+V+AE]", 5),
    Planned("MsPacman", "[SL+V], the authors' code + KL 1 to 0 over 500k", 5),
    Planned("Pong", "A3CTB+SIL", 3),
    Planned("Pong", "[SL+V]", 3),
)


def _seed_cell(run: PublishedRun | None) -> str:
    if run is None:
        return "to make"
    hours, speed = run.summary.get("wall_time_s"), run.summary.get("steps_per_s")
    return ", ".join(
        [*([f"{hours / 3600:.2f} h"] if hours else []), *([f"{speed:.0f}/s"] if speed else [])]
    )


def seeds_table(data: PageData) -> list[str]:
    """The study's rows by seed: each run's wall time and agent steps/s, or "to make"."""
    width = max(p.seeds for p in STUDY_PLAN)
    lines = [
        markdown_row(["game", "method", *(f"seed {s}" for s in range(width)), "made"]),
        markdown_row(["---"] * (width + 3)),
    ]
    for plan in STUDY_PLAN:
        runs = {r.seed: r for r in data.study if (r.game, r.method) == (plan.game, plan.method)}
        cells = [_seed_cell(runs.get(s)) if s < plan.seeds else "" for s in range(width)]
        made = sum(s in runs for s in range(plan.seeds))
        lines.append(markdown_row([plan.game, plan.method, *cells, f"{made} of {plan.seeds}"]))
    return lines


#: NAME -> the function that draws the block ``<!-- generated: NAME -->``
BLOCKS: dict[str, Callable[[PageData], list[str]]] = {
    "choices": choices_table,
    "headline": headline,
    "headline-MsPacman": partial(headline, games=("MsPacman",)),
    "stats-MsPacman": partial(stats_table, game="MsPacman"),
    "stats-Pong": partial(stats_table, game="Pong"),
    "improvements": improvements,
    "goal-intervals": goal_intervals,
    "against-paper": paper_table,
    "goal-means": goal_means,
    "goal-runs": goal_runs,
    "candidates": candidates,
    "runs": runs_page,
    "seeds": seeds_table,
}


def render(text: str, data: PageData, page: str = "the page") -> str:
    """``text`` with each generated block drawn again from ``data``."""

    def draw(match: re.Match) -> str:
        name = match["name"]
        if name not in BLOCKS:
            raise ReportError(
                f"{page}: unknown generated block {name!r} (known: {', '.join(BLOCKS)})"
            )
        body = "\n".join(BLOCKS[name](data))
        return f"{match['open']}{body}\n{match['close']}"

    return BLOCK.sub(draw, text)


def regenerate_stats(data: PageData, write: bool = True) -> list[Path]:
    """The interval report of the runs (``<results>/stats``, its tables and, when
    ``write``, its figures drawn again); returns the tables that were not today's."""
    from torchrl_saev.reporting import interval_report, intervals

    out = data.results / "stats"
    old = {
        name: (out / name).read_text() if (out / name).is_file() else None
        for name in interval_report.TABLES
    }
    found, reps, seed = data.intervals, intervals.DEFAULT_REPS, intervals.DEFAULT_SEED
    if write:
        note = testing_protocol(data.paths)
        study = [plan.method for plan in STUDY_PLAN]  # one game's figure: the study's rows
        interval_report.write_interval_report(found, out, note, reps, seed, game_methods=study)
        new = {name: (out / name).read_text() for name in interval_report.TABLES}
    else:
        with tempfile.TemporaryDirectory() as tmp:
            made = interval_report.write_tables(found, Path(tmp), reps, seed)
            new = {path.name: path.read_text() for path in made}
    return [out / name for name in interval_report.TABLES if new[name] != old[name]]


def regenerate(root: Path, data: PageData, write: bool = True) -> list[Path]:
    """Writes the interval report (:func:`regenerate_stats`) and draws every page's blocks
    again; returns the tables and pages that were not today's (rewritten when ``write``)."""
    stale = regenerate_stats(data, write)
    for name in PAGES:
        page = Path(root) / name
        text = page.read_text()
        new = render(text, data, str(page))
        if new != text:
            stale.append(page)
            if write:
                page.write_text(new)
    return stale


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m torchrl_saev.reporting.pages")
    parser.add_argument("results", type=Path, help="the results folder, e.g. docs/results")
    parser.add_argument("--root", type=Path, default=Path("."), help="the repository root")
    parser.add_argument(
        "--check", action="store_true", help="change nothing; exit 1 if a table is not today's"
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    args = parser.parse_args(argv)

    def work() -> int:
        stale = regenerate(args.root, PageData(args.results), write=not args.check)
        for path in stale:
            print(f"{path}: {'not today' if args.check else 'rewritten'}")
        return 1 if stale and args.check else 0

    return run_command("pages", work, verbose=args.verbose)


if __name__ == "__main__":
    sys.exit(main())
