"""Issue 27's goal on runs: above every baseline run at every test from 100k, no test below
80% of step 0, the last test above step 0; each condition fails on its own."""

from __future__ import annotations

from pathlib import Path

import pytest

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.head_start_goal import check_goal, goal_table, main
from torchrl_saev.reporting.results_page import PublishedRun
from torchrl_saev.reporting.runs import ReportError

BASELINE_S0 = {0: 257.4, 100_160: 503.2, 200_000: 577.9, 300_000: 627.4}
BASELINE_S1 = {0: 268.6, 100_160: 606.1, 200_000: 701.0, 300_000: 539.2}


def run(root: Path, name: str, scores: dict[int, float]) -> PublishedRun:
    """A finished MsPacman run with ``scores`` (its tests land past their interval)."""
    folder = RunDir(root / name)
    folder.write_config(
        {
            "game": "MsPacman",
            "seed": 0,
            "algo": {"label": "A3CTB+SIL", "sil": {"enabled": True}},
            "pretrain": {"name": "sl", "label": "[SL]"},
            "transfer": {"name": "all", "kl_coeff": 1.0},
            "eval": {"steps": 25_000, "num_envs": 1},
        }
    )
    for step, score in scores.items():
        folder.append_score(step, score, 40, step / 170)
    return PublishedRun(folder.path)


@pytest.fixture
def baselines(tmp_path) -> list[PublishedRun]:
    return [
        run(tmp_path, "MsPacman_baseline_s0", BASELINE_S0),
        run(tmp_path, "MsPacman_baseline_s1", BASELINE_S1),
    ]


def test_a_run_above_every_baseline_that_keeps_its_start_meets_the_goal(tmp_path, baselines):
    check = check_goal(
        run(tmp_path, "a", {0: 739.0, 100_000: 620.0, 200_320: 759.0, 300_000: 1047.7}), baselines
    )
    assert check.tests == ("100k", "200k", "300k")
    assert check.shortfalls == ()
    assert check.lowest == 620.0 and check.last == 1047.7
    assert check.met


def test_each_baseline_seed_counts_and_the_shortfall_names_the_highest(tmp_path, baselines):
    # above seed 0 at 100k (503.2) but not above seed 1 (606.1); level with seed 1 at 200k
    scores = {0: 700.0, 100_000: 600.0, 200_000: 701.0, 300_000: 900.0}
    check = check_goal(run(tmp_path, "b", scores), baselines)
    assert [(s.test, s.baseline, s.baseline_score) for s in check.shortfalls] == [
        ("100k", "MsPacman_baseline_s1", 606.1),
        ("200k", "MsPacman_baseline_s1", 701.0),
    ]
    assert str(check.shortfalls[0]) == "100k: 600 (6 below `MsPacman_baseline_s1`)"
    assert not check.met


def test_a_test_under_80_percent_of_step_0_misses_the_goal(tmp_path, baselines):
    # above both baselines everywhere, but 700 < 0.8 * 900 = 720 at 200k
    scores = {0: 900.0, 100_000: 950.0, 200_000: 710.0, 300_000: 1000.0}
    check = check_goal(run(tmp_path, "c", scores), baselines)
    assert check.shortfalls == ()
    assert check.lowest / check.step0 == pytest.approx(710.0 / 900.0)
    assert not check.met
    assert check_goal(run(tmp_path, "c2", scores), baselines, floor=0.75).met


def test_ending_at_or_below_step_0_misses_the_goal(tmp_path, baselines):
    scores = {0: 900.0, 100_000: 950.0, 200_000: 960.0, 300_000: 900.0}
    assert not check_goal(run(tmp_path, "d", scores), baselines).met


def test_step_0_does_not_count_against_the_baselines_nor_tests_before_first(tmp_path, baselines):
    scores = {0: 100.0, 100_000: 90.0, 200_000: 800.0, 300_000: 900.0}
    check = check_goal(run(tmp_path, "e", scores), baselines, first=200_000)
    assert check.tests == ("200k", "300k") and check.met


def test_a_baseline_without_the_test_is_an_error_naming_it(tmp_path, baselines):
    short = run(tmp_path, "MsPacman_baseline_short", {0: 250.0, 100_000: 500.0})
    scores = {0: 700.0, 100_000: 800.0, 200_000: 900.0}
    with pytest.raises(ReportError, match="MsPacman_baseline_short has no test at 200k"):
        check_goal(run(tmp_path, "f", scores), [*baselines, short])


def test_a_run_without_step_0_is_an_error(tmp_path, baselines):
    with pytest.raises(ReportError, match="no step-0 test"):
        check_goal(run(tmp_path, "g", {100_000: 800.0}), baselines)


def test_the_table_and_the_command(tmp_path, baselines, capsys):
    good = run(tmp_path, "good", {0: 739.0, 100_000: 871.0, 200_000: 759.0, 300_000: 1048.0})
    bad = run(tmp_path, "bad", {0: 829.0, 100_000: 922.0, 200_000: 690.0, 300_000: 882.0})
    lines = goal_table([check_goal(good, baselines), check_goal(bad, baselines)])
    assert lines[2] == (
        "| `good` | 739.0 | 3 of 3 tests (100k-300k) | none | 1.03 (floor 0.80) | 1.42 | met |"
    )
    assert lines[3] == (
        "| `bad` | 829.0 | 2 of 3 tests (100k-300k) | 200k: 690 (11 below `MsPacman_baseline_s1`)"
        " | 0.83 (floor 0.80) | 1.06 | missed |"
    )
    argv = [str(good.path), "--baselines", *(str(b.path) for b in baselines)]
    assert main(argv) == 0
    assert capsys.readouterr().out.splitlines()[2] == lines[2]
    assert main([str(good.path), "--baselines", str(tmp_path / "absent")]) != 0
