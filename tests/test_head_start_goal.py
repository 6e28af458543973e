"""The head-start goal on runs: above every baseline run at every test from 100k, no test below
80% of step 0, the last test above step 0; each condition fails on its own."""

from __future__ import annotations

from pathlib import Path

import pytest

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.head_start_goal import (
    check_goal,
    goal_table,
    interval_goals,
    main,
    seed_means,
)
from torchrl_saev.reporting.results_page import PublishedRun
from torchrl_saev.reporting.runs import ReportError

BASELINE_S0 = {0: 257.4, 100_160: 503.2, 200_000: 577.9, 300_000: 627.4}
BASELINE_S1 = {0: 268.6, 100_160: 606.1, 200_000: 701.0, 300_000: 539.2}


BASELINE_S = (BASELINE_S0, BASELINE_S1)


def run(
    root: Path, name: str, scores: dict[int, float], *, seed: int = 0, kl: bool = False
) -> PublishedRun:
    """A finished MsPacman run with ``scores``: the A3CTB+SIL baseline, or with ``kl`` [SL]
    with the KL penalty decayed over 500k."""
    config = {
        "game": "MsPacman",
        "seed": seed,
        "algo": {"label": "A3CTB+SIL", "sil": {"enabled": True}},
        "pretrain": {"name": "none"},
        "eval": {"steps": 25_000, "num_envs": 1},
    }
    if kl:
        config["algo"]["sil"]["load_demos"] = True
        config["pretrain"] = {"name": "sl", "label": "[SL]"}
        config["transfer"] = {"name": "all", "kl_coeff": 1.0, "kl_decay_steps": 500_000}
    folder = RunDir(root / name)
    folder.write_config(config)
    for step, score in scores.items():
        folder.append_score(step, score, 40, step / 170)
    return PublishedRun(folder.path)


BASELINES = {"MsPacman_baseline_s0": BASELINE_S0, "MsPacman_baseline_s1": BASELINE_S1}


def test_a_run_above_every_baseline_that_keeps_its_start_meets_the_goal():
    curve = {0: 739.0, 100_000: 620.0, 200_320: 759.0, 300_000: 1047.7}
    check = check_goal("a", curve, BASELINES)
    assert check.tests == ("100k", "200k", "300k")
    assert check.shortfalls == ()
    assert check.lowest == 620.0 and check.last == 1047.7
    assert check.met


def test_each_baseline_seed_counts_and_the_shortfall_names_the_highest():
    # above seed 0 at 100k (503.2) but not above seed 1 (606.1); level with seed 1 at 200k
    scores = {0: 700.0, 100_000: 600.0, 200_000: 701.0, 300_000: 900.0}
    check = check_goal("b", scores, BASELINES)
    assert [(s.test, s.baseline, s.baseline_score) for s in check.shortfalls] == [
        ("100k", "MsPacman_baseline_s1", 606.1),
        ("200k", "MsPacman_baseline_s1", 701.0),
    ]
    assert str(check.shortfalls[0]) == "100k: 600 (6 below `MsPacman_baseline_s1`)"
    assert not check.met


def test_a_test_under_80_percent_of_step_0_misses_the_goal():
    # above both baselines everywhere, but 700 < 0.8 * 900 = 720 at 200k
    scores = {0: 900.0, 100_000: 950.0, 200_000: 710.0, 300_000: 1000.0}
    check = check_goal("c", scores, BASELINES)
    assert check.shortfalls == ()
    assert check.lowest / check.step0 == pytest.approx(710.0 / 900.0)
    assert not check.met
    assert check_goal("c", scores, BASELINES, floor=0.75).met


def test_ending_at_or_below_step_0_misses_the_goal():
    scores = {0: 900.0, 100_000: 950.0, 200_000: 960.0, 300_000: 900.0}
    assert not check_goal("d", scores, BASELINES).met


def test_step_0_does_not_count_against_the_baselines_nor_tests_before_first():
    scores = {0: 100.0, 100_000: 90.0, 200_000: 800.0, 300_000: 900.0}
    check = check_goal("e", scores, BASELINES, first=200_000)
    assert check.tests == ("200k", "300k") and check.met


def test_a_baseline_without_the_test_is_an_error_naming_it():
    short = {"MsPacman_baseline_short": {0: 250.0, 100_000: 500.0}}
    scores = {0: 700.0, 100_000: 800.0, 200_000: 900.0}
    with pytest.raises(ReportError, match="MsPacman_baseline_short has no test at 200k"):
        check_goal("f", scores, {**BASELINES, **short})


def test_a_run_without_step_0_is_an_error():
    with pytest.raises(ReportError, match="g: no step-0 test"):
        check_goal("g", {100_000: 800.0}, BASELINES)


def test_the_table():
    good = check_goal(
        "good", {0: 739.0, 100_000: 871.0, 200_000: 759.0, 300_000: 1048.0}, BASELINES
    )
    bad = check_goal("bad", {0: 829.0, 100_000: 922.0, 200_000: 690.0, 300_000: 882.0}, BASELINES)
    lines = goal_table([good, bad])
    assert lines[2] == (
        "| `good` | 739.0 | 3 of 3 tests (100k-300k) | none | 1.03 (floor 0.80) | 1.42 | met |"
    )
    assert lines[3] == (
        "| `bad` | 829.0 | 2 of 3 tests (100k-300k) | 200k: 690 (11 below `MsPacman_baseline_s1`)"
        " | 0.83 (floor 0.80) | 1.06 | missed |"
    )


def test_seed_means_average_each_method_at_the_tests_all_its_seeds_have(tmp_path):
    s0 = run(tmp_path, "MsPacman_baseline_s0", BASELINE_S0, seed=0)
    s1 = run(tmp_path, "MsPacman_baseline_s1", {**BASELINE_S1, 400_000: 848.0}, seed=1)
    other = run(tmp_path, "MsPacman_kl_s0", {0: 739.0, 100_000: 871.0}, kl=True)
    means = seed_means([s0, s1, other])
    assert sorted(means) == [
        "A3CTB+SIL, MsPacman, mean of 2 seeds",
        "[SL] + KL 1 to 0 over 500k, MsPacman, mean of 1 seed",
    ]
    baseline = means["A3CTB+SIL, MsPacman, mean of 2 seeds"]
    assert sorted(baseline) == [0, 100_160, 200_000, 300_000]  # 400k: seed 1 alone
    assert baseline[100_160] == pytest.approx((503.2 + 606.1) / 2)
    assert baseline[300_000] == pytest.approx((627.4 + 539.2) / 2)


def test_the_command_checks_runs_or_their_seed_means(tmp_path, capsys):
    base = [run(tmp_path, f"MsPacman_baseline_s{i}", c, seed=i) for i, c in enumerate(BASELINE_S)]
    kl = [
        run(
            tmp_path,
            "MsPacman_kl_s0",
            {0: 739.0, 100_000: 871.0, 200_000: 759.0, 300_000: 1048.0},
            kl=True,
        ),
        run(
            tmp_path,
            "MsPacman_kl_s1",
            {0: 829.0, 100_000: 922.0, 200_000: 690.0, 300_000: 882.0},
            kl=True,
            seed=1,
        ),
    ]
    argv = [*(str(r.path) for r in kl), "--baselines", *(str(b.path) for b in base)]
    assert main(argv) == 0
    rows = capsys.readouterr().out.splitlines()[2:]
    assert [r.split(" | ")[0] for r in rows] == ["| `MsPacman_kl_s0`", "| `MsPacman_kl_s1`"]
    assert [r.split(" | ")[-1] for r in rows] == ["met |", "missed |"]
    # the means: 805.5 / 724.5 at 200k against the baseline's (577.9 + 701.0) / 2 = 639.45
    assert main([*argv, "--seed-means"]) == 0
    (row,) = capsys.readouterr().out.splitlines()[2:]
    assert row == (
        "| `[SL] + KL 1 to 0 over 500k, MsPacman, mean of 2 seeds` | 784.0 | 3 of 3 tests"
        " (100k-300k) | none | 0.92 (floor 0.80) | 1.23 | met |"
    )
    assert main([str(kl[0].path), "--baselines", str(tmp_path / "absent")]) != 0


# The interval form: five seeds of each, the same score at a test unless a test says
# otherwise, so that each CI is the point itself and every margin is worked out by hand.
STEP0_SEEDS = (800.0, 900.0, 1000.0, 1100.0, 5000.0)  # IQM: (900 + 1000 + 1100) / 3 = 1000
ABOVE = {100_160: 900.0, 200_000: 950.0, 300_000: 1200.0}
FLAT_BASELINE = {0: 250.0, 100_160: 500.0, 200_000: 600.0, 300_000: 650.0}


def seeds_of(tmp_path: Path, curve: dict[int, float], n: int = 5, step0=STEP0_SEEDS) -> list:
    """``n`` seeds of [SL] + KL with ``curve`` from 100k on and ``step0[seed]`` at 0."""
    return [
        run(tmp_path, f"MsPacman_kl_s{s}", {0: step0[s], **curve}, seed=s, kl=True).path
        for s in range(n)
    ]


def baseline_seeds(tmp_path: Path, n: int = 5) -> list:
    return [run(tmp_path, f"MsPacman_baseline_s{s}", FLAT_BASELINE, seed=s).path for s in range(n)]


def test_the_interval_form_is_met_when_every_interval_lies_above(tmp_path):
    (check,) = interval_goals(seeds_of(tmp_path, ABOVE), baseline_seeds(tmp_path), reps=500)
    assert (check.method, check.n, check.step0) == ("[SL] + KL 1 to 0 over 500k", 5, 1000.0)
    assert check.tests == ("100k", "200k", "300k")
    (against,) = check.against
    assert (against.baseline, against.n) == ("A3CTB+SIL", 5)
    assert against.iqm_margin == {"100k": 400.0, "200k": 350.0, "300k": 550.0}
    assert against.improvement_margin == {"100k": 0.5, "200k": 0.5, "300k": 0.5}
    assert [(s.seed, s.lowest_test, s.lowest, s.last) for s in check.seeds] == [
        (s, "100k", 0.9, 1.2) for s in range(5)
    ]
    assert check.failures() == [] and check.met


def test_the_interval_form_says_where_it_fails_and_by_how_much(tmp_path):
    below = {**ABOVE, 200_000: 590.0}  # 10 under the baseline's 600, 0.59 of step 0
    (check,) = interval_goals(seeds_of(tmp_path, below), baseline_seeds(tmp_path, 4), reps=500)
    assert check.failures() == [
        "4 seed(s) of `A3CTB+SIL` (the goal asks 5)",
        "IQM CI not above `A3CTB+SIL`'s at 200k (by 10)",
        "P(improvement over `A3CTB+SIL`) CI not above 0.5 at 200k (by 0.50)",
        *(f"seed {s}: 200k at 0.59 of the step-0 IQM (floor 0.80)" for s in range(5)),
    ]
    assert not check.met
    # the seeds' IQM is where the network starts: seed 0's 800 at step 0 does not count
    ends_low = {**ABOVE, 300_000: 1000.0}
    (check,) = interval_goals(
        seeds_of(tmp_path / "low", ends_low), baseline_seeds(tmp_path / "low"), reps=500
    )
    assert check.failures() == [f"seed {s}: last test at 1.00 of the step-0 IQM" for s in range(5)]


def test_one_seed_has_no_interval_and_the_command_says_so(tmp_path, capsys):
    mine = seeds_of(tmp_path, ABOVE, n=1)
    base = baseline_seeds(tmp_path, 2)
    argv = [*map(str, mine), "--baselines", *map(str, base), "--intervals", "--reps", "500"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[2] == (
        "| [SL] + KL 1 to 0 over 500k | MsPacman | A3CTB+SIL | 1 vs 2 | 0 of 3 tests (100k-300k)"
        " | 0 of 3 tests (100k-300k) |"
    )
    assert lines[6] == (
        "| [SL] + KL 1 to 0 over 500k | MsPacman | 0 | 800.0 | 1.12 at 100k (floor 0.80) | 1.50 |"
    )
    assert lines[-1] == (
        "- [SL] + KL 1 to 0 over 500k, MsPacman: missed: 1 seed(s) of the method (the goal asks"
        " 5); 2 seed(s) of `A3CTB+SIL` (the goal asks 5); IQM CI not above `A3CTB+SIL`'s: no CI"
        " at any test (one run on a side); P(improvement over `A3CTB+SIL`) CI not above 0.5: no"
        " CI at any test (one run on a side)"
    )
