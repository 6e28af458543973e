"""The results pages say what their committed runs measured: every score in the runs page's
tables is the one the cited ``scores.csv`` holds at that step, every generated block of the
pages is what ``python -m torchrl_saev.reporting.pages`` draws from those files today, and
the pages stay short and describe the results as they are."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import pytest
import yaml

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.interval_report import TABLES
from torchrl_saev.reporting.intervals import Estimate
from torchrl_saev.reporting.pages import (
    BLOCK,
    PAGES,
    PageData,
    against_baseline,
    choices_table,
    headline,
    main,
    regenerate,
    render,
    seeds_table,
)
from torchrl_saev.reporting.results_page import collect_run, run_summary, tables
from torchrl_saev.reporting.runs import ReportError

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
RUNS_PAGE = RESULTS / "runs.md"


def parse_steps(text: str) -> int:
    scale = {"k": 1_000, "M": 1_000_000}.get(text[-1], 1)
    return round(float(text[:-1] if scale > 1 else text) * scale)


def score_tables(page: str) -> list[tuple[list[int], list[list[str]]]]:
    """The page's score tables: (the step columns, the rows' cells)."""
    found = []
    for block in re.split(r"\n(?=### )", page):
        if not block.startswith("### ") or ": testing score" not in block.splitlines()[0]:
            continue
        rows = [
            [c.strip() for c in line.strip().strip("|").split("|")]
            for line in block.splitlines()
            if line.startswith("|")
        ]
        header, body = rows[0], rows[2:]
        assert header[:2] == ["method", "seed"] and header[-1] == "run", header
        found.append(([parse_steps(h) for h in header[2:-1]], body))
    return found


def test_every_score_on_the_runs_page_is_the_cited_scores_csv():
    page = RUNS_PAGE.read_text()
    checked = 0
    for steps, body in score_tables(page):
        for cells in body:
            if not cells[-1].startswith("`"):
                continue  # the random policy's and the demonstrations' rows
            scores_csv = RESULTS / cells[-1].strip("`") / "scores.csv"
            with open(scores_csv, newline="") as f:
                stored = {int(r["step"]): float(r["score"]) for r in csv.DictReader(f)}
            # a column is a testing step rounded for display (100k for 100,160): pair the
            # row's filled cells with the stored rows in step order
            shown = [(col, cell) for col, cell in zip(steps, cells[2:-1], strict=True) if cell]
            assert len(shown) == len(stored), scores_csv
            for (col, cell), step in zip(shown, sorted(stored), strict=True):
                assert abs(col - step) <= 0.005 * step, (scores_csv, col, step)
                assert cell == f"{stored[step]:.1f}", (scores_csv, step)
            checked += len(stored)
    assert checked > 0


@pytest.fixture(scope="module")
def data() -> PageData:
    """The committed runs and their interval estimates, bootstrapped once for the module."""
    return PageData(RESULTS)


def test_regenerating_the_pages_from_the_committed_runs_changes_nothing(data):
    """The stats tables (stats.csv, probability_of_improvement.csv, intervals.md) and every
    generated block; the figures are not drawn."""
    assert regenerate(ROOT, data, write=False) == []


def generated(text: str, name: str) -> list[str]:
    """The lines of the block ``name`` in ``text``."""
    bodies = [m["body"] for m in BLOCK.finditer(text) if m["name"] == name]
    assert len(bodies) == 1, name
    return bodies[0].rstrip("\n").splitlines()


def first_screen() -> list[str]:
    lines = (ROOT / "README.md").read_text().splitlines()
    return lines[: lines.index("## Two commands")]


def test_the_readme_first_screen_is_short_and_its_numbers_are_the_generated_ones(data):
    screen = first_screen()
    assert len(screen) <= 35
    assert "docs/results.md" in "\n".join(screen[:25])
    assert "benchmarks/README.md" in "\n".join(screen)
    choices = generated("\n".join(screen) + "\n", "choices")
    assert choices == choices_table(data)
    # the baseline's row quotes stats.csv's IQM and CI at 100k and 1M, and its n
    with open(RESULTS / "stats" / "stats.csv", newline="") as f:
        stats = {(r["game"], r["method"], r["step"]): r for r in csv.DictReader(f)}
    row = next(line for line in choices if line.startswith("| `+method=baseline` |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    for cell, step in zip(cells[2:4], ("100k", "1M"), strict=True):
        s = stats["MsPacman", "A3CTB+SIL", step]
        iqm, low, high = (float(s[k]) for k in ("iqm", "ci_low", "ci_high"))
        assert cell == f"{iqm:,.0f} [{low:,.0f}, {high:,.0f}]"
    assert cells[4] == s["n"]


@pytest.mark.parametrize(
    ("page", "most"),
    [
        ("docs/results.md", 250),
        ("docs/head_start.md", 150),
        ("benchmarks/README.md", 200),
    ],
)
def test_a_page_is_short_and_has_no_dates_of_work_or_issue_numbers(page, most):
    text = (ROOT / page).read_text()
    assert len(text.splitlines()) <= most
    prose = BLOCK.sub("", text)  # a generated table's dates are its runs' provenance
    assert not re.findall(r"\b20\d\d-\d\d-\d\d\b|\bissues? \d+", prose, re.IGNORECASE)


def test_the_seeds_table_gives_each_planned_seed_its_run_or_to_make(data):
    rows = {
        tuple(c.strip() for c in line.strip("|").split("|"))[:2]: line
        for line in seeds_table(data)[2:]
    }
    baseline = [c.strip() for c in rows["MsPacman", "A3CTB+SIL"].strip("|").split("|")]
    summary = yaml.safe_load((RESULTS / "runs/MsPacman_baseline_s0/summary.yaml").read_text())
    wall, speed = summary["wall_time_s"] / 3600, summary["steps_per_s"]
    assert baseline[2] == f"{wall:.2f} h, {speed:.0f}/s"
    made = sum(c != "to make" for c in baseline[2:7])
    assert baseline[7] == f"{made} of 5"
    pong = [c.strip() for c in rows["Pong", "A3CTB+SIL"].strip("|").split("|")]
    assert pong[5:7] == ["", ""] and pong[7].endswith("of 3")  # Pong's rows: three seeds


def estimate(iqm: float, low: float = math.nan, high: float = math.nan, n: int = 1) -> Estimate:
    return Estimate("MsPacman", "m", "100k-1M", n, iqm, low, high)


def test_a_claim_says_where_the_method_lies_against_the_baselines_interval():
    base = estimate(600.0, 500.0, 700.0, n=4)
    assert against_baseline(estimate(701.0), base) == "above its CI"
    assert against_baseline(estimate(650.0), base) == "inside its CI"
    assert against_baseline(estimate(499.0), base) == "below its CI"
    assert against_baseline(estimate(800.0, 701.0, 900.0, 3), base) == "its CI wholly above theirs"
    assert against_baseline(estimate(400.0, 300.0, 499.0, 3), base) == "its CI wholly below theirs"
    assert against_baseline(estimate(650.0, 690.0, 900.0, 3), base) == "the CIs overlap"
    one = estimate(600.0)
    assert against_baseline(estimate(601.0, 550.0, 650.0, 3), one) == "above its one run"
    assert against_baseline(estimate(600.0), one) == "not above its one run"


def test_the_headline_states_every_claim_with_the_tables_numbers(data):
    lines = headline(data)
    paper = [line for line in lines if "(beyond the paper)" not in line]
    with open(RESULTS / "stats" / "stats.csv", newline="") as f:
        stats = {(r["game"], r["method"], r["step"]): r for r in csv.DictReader(f)}
    games = {game for game, _, _ in stats}
    expected = [(g, m) for g in sorted(games) for m in ("[SL]", "[SL+V]", "[SL+V+AE]")]
    assert [(line[2:].split(",")[0], line.split("**")[1]) for line in paper] == [
        (g, m) for g, m in expected if (g, m, "100k-1M") in stats
    ]
    base = stats["MsPacman", "A3CTB+SIL", "100k-1M"]
    low, high = float(base["ci_low"]), float(base["ci_high"])
    quoted = f"`A3CTB+SIL`'s {float(base['iqm']):.1f} [{low:.1f}, {high:.1f}] (n={base['n']})"
    assert all(quoted in line for line in lines if line.startswith("- MsPacman"))
    assert lines[-1].count("against `") == 2  # the option against both baselines
    option = lines[-1].split("**")[1].strip("`").split("=")[1]
    label = next(m for g, m, _ in stats if g == "MsPacman" and "authors' code + KL" in m)
    assert option == "sl_v_code_all_kl"
    tests = [s for g, m, s in stats if (g, m) == ("MsPacman", label) and s not in ("0", "100k-1M")]
    for against in ("A3CTB+SIL", "A3CTB+SIL, demos in D"):
        low = [float(stats["MsPacman", label, s]["ci_low"]) for s in tests]
        high = [float(stats["MsPacman", against, s]["ci_high"]) for s in tests]
        above = sum(mine > theirs for mine, theirs in zip(low, high, strict=True))
        said = f"`{against}`'s"
        part = lines[-1].split(said)[1].split("P(improvement)")[0]
        assert f"(at single tests: wholly above at {above} of {len(tests)} tests)" in part


INTERVAL = re.compile(r"-?[\d,]+(?:\.\d+)? \[-?[\d,.]+, -?[\d,.]+\]")


@pytest.mark.parametrize("page", ["README.md", "docs/results.md"])
def test_every_interval_the_prose_quotes_is_one_a_generated_table_prints(page):
    """Typed sentences go stale when a run is collected: an interval quoted in the prose
    must be printed, as it is quoted, by one of the page's generated tables."""
    text = (ROOT / page).read_text()
    tables = "\n".join(m["body"] for m in BLOCK.finditer(text))
    quoted = INTERVAL.findall(BLOCK.sub("", text))
    assert [q for q in quoted if q not in tables] == []


def test_the_results_page_names_the_prior_art_of_the_options():
    text = (ROOT / "docs" / "results.md").read_text()
    assert "Kickstarting Deep Reinforcement Learning" in text
    assert "DQfD" in (ROOT / "docs" / "head_start.md").read_text()


@pytest.fixture
def run(tmp_path) -> RunDir:
    run = RunDir(tmp_path / "study" / "Pong_baseline_s0")
    run.write_config(
        {
            "game": "Pong",
            "seed": 0,
            "algo": {"label": "A3CTB+SIL", "sil": {"enabled": True, "load_demos": False}},
            "pretrain": {"name": "none"},
            "transfer": {"name": "all"},
            "eval": {"steps": 25_000, "num_envs": 1},
        }
    )
    for step, score in ((0, -20.5), (100_000, -19.25)):
        run.append_score(step, score, 3, step / 250)
    scalars = run.logs / "train" / "scalars"
    (scalars / "train").mkdir(parents=True)
    (scalars / "sil").mkdir()
    (scalars / "train" / "steps_per_s.csv").write_text("10000,200\n20000,300\n30000,250\n")
    (scalars / "sil" / "sample_ratio.csv").write_text("10000,1.2\n30000,1.5\n")
    (run.path / ".hydra").mkdir()
    (run.path / ".hydra" / "overrides.yaml").write_text(
        yaml.safe_dump(["+sweep=evidence", "game=Pong", "+method=baseline"])
    )
    return run


def test_a_collected_run_carries_its_summary_and_makes_a_table(run, tmp_path):
    summary = run_summary(run)
    assert summary == {
        "steps": 100_000,
        "wall_time_s": 400.0,
        "steps_per_s": 250.0,  # the median of the logged windows
        "sil_sample_ratio": 1.5,  # the last
        "command": "python -m torchrl_saev.train +sweep=evidence game=Pong +method=baseline",
    }
    into = tmp_path / "published"
    copy = collect_run(run, into, beside="the tests, 10 min")
    assert sorted(p.name for p in copy.iterdir()) == ["config.yaml", "scores.csv", "summary.yaml"]
    assert yaml.safe_load((copy / "summary.yaml").read_text())["beside"] == "the tests, 10 min"
    text = tables(into)
    assert "### Pong: testing score (25,000-step tests on 1 env)" in text
    assert "| A3CTB+SIL | 0 | -20.5 | -19.2 | `runs/Pong_baseline_s0` |" in text
    # no provenance.yaml: where and when it ran is not known; 400 s is 0.11 h
    assert (
        "| `runs/Pong_baseline_s0` | A3CTB+SIL | 0 | none | ? | ? | ? cores, ? | 0.11 h | 250.0 "
        "| 1.5 | the tests, 10 min | `python -m torchrl_saev.train" in text
    )


def test_a_block_is_drawn_again_between_its_markers(run, tmp_path):
    into = tmp_path / "published"
    collect_run(run, into)
    page = "before\n<!-- generated: runs -->\nstale\n<!-- end: runs -->\nafter\n"
    drawn = render(page, PageData(into))
    assert drawn == f"before\n<!-- generated: runs -->\n{tables(into)}\n<!-- end: runs -->\nafter\n"
    assert render(drawn, PageData(into)) == drawn
    with pytest.raises(ReportError, match="notes.md: unknown generated block 'scores'"):
        render("<!-- generated: scores -->\n<!-- end: scores -->", PageData(into), "notes.md")


def test_pages_check_says_a_stale_page_and_pages_rewrites_it(run, tmp_path, capsys):
    into = tmp_path / "published"
    collect_run(run, into)
    root = tmp_path / "repo"
    for name in PAGES:
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text("# page\n")
    stale = root / "docs" / "results" / "runs.md"
    stale.write_text("<!-- generated: runs -->\n<!-- end: runs -->\n")
    args = [str(into), "--root", str(root)]
    assert main([*args, "--check"]) == 1
    assert stale.read_text() == "<!-- generated: runs -->\n<!-- end: runs -->\n"
    stats = [into / "stats" / name for name in TABLES]
    assert capsys.readouterr().out == "".join(f"{p}: not today\n" for p in [*stats, stale])
    assert not (into / "stats").exists()
    assert main(args) == 0
    assert tables(into) in stale.read_text()
    assert (into / "stats" / "iqm_Pong.png").is_file()  # the figures are drawn too
    assert main([*args, "--check"]) == 0
