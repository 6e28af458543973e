"""The documentation pages' generated blocks: every table of the README's first screen,
``docs/results.md``, ``docs/head_start.md`` and ``docs/results/runs.md`` is drawn from the
committed runs (``docs/results``) between two markers::

    <!-- generated: NAME -->
    ...
    <!-- end: NAME -->

and :data:`BLOCKS` names the function that draws each (NAME -> lines). One command
rewrites them all, and ``--check`` changes nothing and exits 1 if a page is not today's:

    python -m torchrl_saev.reporting.pages docs/results [--check]
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from torchrl_saev.reporting.head_start_goal import check_goal, curves, goal_table, seed_means
from torchrl_saev.reporting.head_start_table import candidate_tables
from torchrl_saev.reporting.results_page import PublishedRun, study_runs, tables
from torchrl_saev.reporting.runs import ReportError, format_steps, markdown_row
from torchrl_saev.reporting.seed_summary import MethodRuns, by_method, cell, find_method, seed_table

#: the pages with generated blocks, relative to the repository root
PAGES = ("README.md", "docs/results.md", "docs/head_start.md", "docs/results/runs.md")
BLOCK = re.compile(
    r"(?P<open><!-- generated: (?P<name>[\w-]+) -->\n)(?P<body>.*?)"
    r"(?P<close><!-- end: (?P=name) -->)",
    re.DOTALL,
)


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


def _seeds(group: MethodRuns) -> str:
    return f"{group.seeds} seed{'s' if group.seeds > 1 else ''}"


def choices_table(results: Path) -> list[str]:
    """What to run: each choice's scores at 100k and 1M (the seeds' mean and range)."""
    groups = by_method(study_runs(results))
    lines = [
        markdown_row(["method", "what it does", "100k", "1M", "seeds", "command"]),
        markdown_row(["---"] * 6),
    ]
    for c in CHOICES:
        g = find_method(groups, c.game, c.method)
        row = [c.name, c.does, cell(g.at("100k")), cell(g.at("1M")), g.seeds, f"`{c.command}`"]
        lines.append(markdown_row(row))
    return lines


def stats_table(results: Path, game: str) -> list[str]:
    """A game's methods: the seeds' mean (range) at 0, 100k, 500k and 1M and over each
    seed's tests from 100k, with the seed count."""
    digits = 1 if game == "Pong" else 0
    return seed_table(by_method(study_runs(results)), game, digits)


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


def _tests_above(group: MethodRuns, against: MethodRuns) -> str:
    """At how many tests from 100k the seeds' mean is above ``against``'s."""
    tests = [t for t in dict.fromkeys(_labels(group)) if t != "0"]
    means = [(_mean(group.at(t)), _mean(against.at(t))) for t in tests]
    above = sum(1 for ours, theirs in means if ours > theirs)
    return f"{above} of {len(tests)}"


def _labels(group: MethodRuns) -> list[str]:
    return [format_steps(s) for s in sorted(group.runs[0].scores)]


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values)


def paper_table(results: Path) -> list[str]:
    """The paper's claims against ours: per method, its step-0 score, the tests from 100k
    at which its seeds' mean is above the compared method's, and its mean over them."""
    groups = by_method(study_runs(results))
    lines = [
        markdown_row(
            ["the paper says", "method (seeds)", "step 0", "tests above", "mean 100k-1M", "against"]
        ),
        markdown_row(["---"] * 6),
    ]
    for claim in CLAIMS:
        against = find_method(groups, claim.game, claim.against)
        digits = 1 if claim.game == "Pong" else 0
        vs = (
            f"{claim.against} ({_seeds(against)}): {cell(against.at('0'), digits)} at step 0, "
            f"{cell(against.means(), digits)} over 100k-1M"
        )
        for i, method in enumerate(claim.methods):
            g = find_method(groups, claim.game, method)
            row = [
                claim.says if i == 0 else "",
                f"{method} ({_seeds(g)})",
                cell(g.at("0"), digits),
                _tests_above(g, against),
                cell(g.means(), digits),
                vs if i == 0 else "",
            ]
            lines.append(markdown_row(row))
    return lines


def _mspacman(runs: Sequence[PublishedRun]) -> tuple[list[PublishedRun], list[PublishedRun]]:
    """MsPacman's pre-trained runs and its baselines' runs (no pre-training)."""
    mine = [r for r in runs if r.game == "MsPacman"]
    return [r for r in mine if r.pretrained], [r for r in mine if not r.pretrained]


def goal_means(results: Path) -> list[str]:
    """The head-start goal on each pre-trained MsPacman method's mean over its seeds,
    against each baseline method's mean over its seeds: per method, the tests at which it
    is not above them."""
    pretrained, baselines = _mspacman(study_runs(results))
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


def goal_runs(results: Path) -> list[str]:
    """The head-start goal on each candidate run that reached 1M, against every baseline
    run on its own."""
    candidates = Path(results) / "head_start"
    pretrained, baselines = _mspacman(study_runs(results))
    mine = [r for r in pretrained if r.path.parent.parent == candidates]
    return goal_table([check_goal(n, c, curves(baselines)) for n, c in curves(mine).items()])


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


def candidates(results: Path) -> list[str]:
    refs = [Path(results) / "runs" / name for name in CANDIDATE_REFERENCES]
    return candidate_tables(Path(results) / "head_start", refs).rstrip("\n").splitlines()


def runs_page(results: Path) -> list[str]:
    return tables(results).splitlines()


#: NAME -> the function that draws the block ``<!-- generated: NAME -->``
BLOCKS: dict[str, Callable[[Path], list[str]]] = {
    "choices": choices_table,
    "stats-MsPacman": partial(stats_table, game="MsPacman"),
    "stats-Pong": partial(stats_table, game="Pong"),
    "against-paper": paper_table,
    "goal-means": goal_means,
    "goal-runs": goal_runs,
    "candidates": candidates,
    "runs": runs_page,
}


def render(text: str, results: Path, page: str = "the page") -> str:
    """``text`` with each generated block drawn again from ``results``."""

    def draw(match: re.Match) -> str:
        name = match["name"]
        if name not in BLOCKS:
            raise ReportError(
                f"{page}: unknown generated block {name!r} (known: {', '.join(BLOCKS)})"
            )
        body = "\n".join(BLOCKS[name](results))
        return f"{match['open']}{body}\n{match['close']}"

    return BLOCK.sub(draw, text)


def regenerate(root: Path, results: Path, write: bool = True) -> list[Path]:
    """Draws every page's blocks again; returns the pages that were not today's (rewritten
    when ``write``)."""
    stale = []
    for name in PAGES:
        page = Path(root) / name
        text = page.read_text()
        new = render(text, Path(results), str(page))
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
        "--check", action="store_true", help="change nothing; exit 1 if a page is not today's"
    )
    args = parser.parse_args(argv)
    stale = regenerate(args.root, args.results, write=not args.check)
    for page in stale:
        print(f"{page}: {'not today' if args.check else 'rewritten'}")
    return 1 if stale and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
