"""docs/results.md says what its committed runs measured: every score in its tables is the
one the cited ``scores.csv`` holds at that step, and the page carries the tables that
``results_page tables`` draws from those files today."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest
import yaml

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.results_page import collect_run, run_summary, tables

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "results.md"
RESULTS = ROOT / "docs" / "results"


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


def test_every_score_on_the_page_is_the_cited_scores_csv():
    page = PAGE.read_text()
    checked = 0
    for steps, body in score_tables(page):
        for cells in body:
            if not cells[-1].startswith("`runs/"):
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


def test_the_page_carries_todays_tables():
    assert tables(RESULTS) in PAGE.read_text()


def test_the_readme_links_the_results_page_on_its_first_screen():
    first_screen = "\n".join((ROOT / "README.md").read_text().splitlines()[:25])
    assert "docs/results.md" in first_screen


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
    assert "| none | the tests, 10 min | `python -m torchrl_saev.train" in text
