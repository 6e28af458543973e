"""Interval estimates over seeds with rliable: the IQM and the probability of improvement
against values worked out by hand, their bootstrap CIs against the exact bootstrap
distribution, seeded to the digit, one run without a CI, and the command on committed runs."""

from __future__ import annotations

import csv
import itertools
import shutil
from pathlib import Path

import numpy as np
import pytest
from rliable import library, metrics

from torchrl_saev.report import main
from torchrl_saev.reporting.intervals import (
    bootstrap,
    estimate_table,
    improvement_estimates,
    improvement_table,
    interval_estimates,
    iqm,
    iqm_estimates,
    performance_profiles,
    probability_of_improvement,
    score_distribution,
    seed_scores,
    window_means,
)
from torchrl_saev.reporting.runs import Run

REPS = 2_000
ROOT = Path(__file__).resolve().parents[1]
STEPS = [0, 100_160, 200_000, 300_160]


def runs(method: str, curves: list[list[float]], steps=STEPS, game: str = "MsPacman") -> list[Run]:
    """One run per seed of ``method`` with testing scores ``curves[seed]`` at ``steps``."""
    return [
        Run(
            path=Path(f"{method}_s{seed}"),
            game=game,
            seed=seed,
            method=method,
            steps=np.array(steps[: len(curve)], dtype=np.int64),
            scores=np.array(curve, dtype=np.float64),
        )
        for seed, curve in enumerate(curves)
    ]


def test_the_iqm_is_the_mean_of_the_runs_left_after_cutting_a_quarter_from_each_end():
    # 5 runs: int(5 / 4) = 1 cut from each end, the mean of the middle 3 (200, 300, 400);
    # 4 runs: the middle 2; 3 and 2 runs: nothing is cut, the plain mean
    columns = [
        ([10_000.0, 100.0, 300.0, 200.0, 400.0], 300.0),
        ([1.0, 100.0, 2.0, 3.0], 2.5),
        ([1.0, 2.0, 9.0], 4.0),
        ([503.243, 606.053], 554.648),
    ]
    for column, expected in columns:
        x = np.array(column)[:, None]
        assert iqm(x) == pytest.approx([expected])
        assert iqm(x)[0] == pytest.approx(metrics.aggregate_iqm(x))
    # each column on its own, as rliable's aggregate_iqm of that column
    x = np.random.RandomState(0).normal(700, 100, (5, 4))
    np.testing.assert_allclose(iqm(x), [metrics.aggregate_iqm(x[:, j]) for j in range(4)])


def test_the_probability_of_improvement_counts_every_pair_and_ties_as_half():
    # x over y: pairs (3,1) (4,1) (4,3) above, (3,3) a tie, (3,5) (4,5) below: 3.5 / 6
    x = np.array([[3.0, 1.0], [4.0, 2.0]])
    y = np.array([[1.0, 2.0], [3.0, 2.0], [5.0, 2.0]])
    # second column: (1,2) x3 below, (2,2) x3 ties: 1.5 / 6
    np.testing.assert_allclose(probability_of_improvement(x, y), [3.5 / 6, 0.25])
    for j in range(2):
        rliable_value = metrics.probability_of_improvement(x[:, [j]], y[:, [j]])
        assert probability_of_improvement(x, y)[j] == pytest.approx(rliable_value)
    same = np.array([[1.0], [2.0], [3.0]])
    assert probability_of_improvement(same, same) == pytest.approx([0.5])


def test_the_iqm_ci_matches_the_exact_bootstrap_distribution():
    scores = np.array([100.0, 200.0, 400.0, 700.0, 1100.0])
    # every one of the 5^5 equally likely resamples, its IQM: the mean of the middle 3
    exact = np.array(
        [np.sort(scores[list(i)])[1:4].mean() for i in itertools.product(range(5), repeat=5)]
    )
    point, low, high = bootstrap(scores[:, None], iqm, reps=20_000, seed=0)
    assert point == pytest.approx([(200.0 + 400.0 + 700.0) / 3])
    assert np.quantile(exact, 0.015) <= low[0] <= np.quantile(exact, 0.035)
    assert np.quantile(exact, 0.965) <= high[0] <= np.quantile(exact, 0.985)
    # two runs: a quarter of the resamples are the lower run twice, a quarter the higher,
    # so the 2.5% and 97.5% points are the two runs themselves
    _, low, high = bootstrap(np.array([[503.243], [606.053]]), iqm, reps=REPS, seed=0)
    assert (low[0], high[0]) == (503.243, 606.053)


def test_the_improvement_ci_resamples_each_side_on_its_own():
    # x's resamples: {1,1} -> 0, {1,3} -> 0.5, {3,3} -> 1 against y always (2, 2)
    x, y = np.array([[1.0], [3.0]]), np.array([[2.0], [2.0]])
    point, low, high = bootstrap([x, y], probability_of_improvement, reps=REPS, seed=0)
    assert (point[0], low[0], high[0]) == (0.5, 0.0, 1.0)
    above = np.array([[10.0], [11.0]])
    point, low, high = bootstrap([above, y], probability_of_improvement, reps=REPS, seed=0)
    assert (point[0], low[0], high[0]) == (1.0, 1.0, 1.0)


def test_the_bootstrap_is_seeded_and_leaves_numpys_generator_as_it_was():
    data = np.random.RandomState(3).normal(700, 100, (5, 6))
    np.random.seed(1)
    first = bootstrap(data, iqm, reps=REPS, seed=7)
    np.random.seed(2)  # the caller's state does not reach the estimate
    again = bootstrap(data, iqm, reps=REPS, seed=7)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    other = bootstrap(data, iqm, reps=REPS, seed=8)
    assert not np.array_equal(first[1], other[1])
    np.random.seed(5)
    expected = np.random.rand()
    np.random.seed(5)
    bootstrap(data, iqm, reps=REPS, seed=7)
    assert np.random.rand() == expected


def test_tests_are_matched_as_printed_and_a_missing_one_is_nan():
    (only,) = seed_scores(
        runs("A3CTB+SIL", [[1.0, 2.0, 3.0, 4.0], [5.0, 6.0]], steps=[0, 100_000, 200_000, 300_160])
    )
    assert only.tests == ("0", "100k", "200k", "300k")
    np.testing.assert_array_equal(only.steps, [0, 100_000, 200_000, 300_160])
    np.testing.assert_array_equal(only.values[1], [5.0, 6.0, np.nan, np.nan])
    # the mean of the tests 100k-300k: seed 0's (2 + 3 + 4) / 3, seed 1 has not got there
    np.testing.assert_array_equal(window_means(only, (100_000, 300_000)), [3.0, np.nan])
    assert np.isnan(window_means(only, (100_000, 1_000_000))).all()  # no run reached 1M


def test_estimates_count_the_seeds_at_each_test_and_one_seed_has_no_ci():
    (scores,) = seed_scores(runs("A3CTB+SIL", [[1.0, 2.0, 3.0, 4.0], [5.0, 6.0]]))
    rows = iqm_estimates(scores, reps=REPS, window=(100_000, 300_000))
    assert [(e.step, e.n) for e in rows] == [
        ("0", 2),
        ("100k", 2),
        ("200k", 1),
        ("300k", 1),
        ("100k-300k", 1),
    ]
    assert (rows[1].iqm, rows[1].ci_low, rows[1].ci_high) == (4.0, 2.0, 6.0)
    assert rows[2].iqm == 3.0 and np.isnan(rows[2].ci_low) and np.isnan(rows[2].ci_high)
    assert rows[4].iqm == 3.0 and np.isnan(rows[4].ci_low)


def test_improvement_over_a_one_seed_baseline_has_no_ci():
    (mine,) = seed_scores(runs("[SL]", [[5.0, 6.0, 7.0], [5.0, 8.0, 1.0]]))
    (base,) = seed_scores(runs("A3CTB+SIL", [[5.0, 7.0, 2.0]]))
    rows = improvement_estimates(mine, base, reps=REPS, window=(100_000, 200_000))
    # 0: two ties; 100k: 6 < 7, 8 > 7; 200k: 7 > 2, 1 < 2; the means: 6.5 > 4.5, 4.5 = 4.5
    assert [(i.step, i.n, i.n_baseline, i.probability) for i in rows] == [
        ("0", 2, 1, 0.5),
        ("100k", 2, 1, 0.5),
        ("200k", 2, 1, 0.5),
        ("100k-200k", 2, 1, 0.75),
    ]
    assert all(np.isnan(i.ci_low) and np.isnan(i.ci_high) for i in rows)


def test_every_method_is_compared_with_each_baseline_on_its_game():
    found = interval_estimates(
        runs("A3CTB+SIL", [[1.0, 2.0], [2.0, 3.0]])
        + runs("A3CTB+SIL, demos in D", [[1.0, 1.0], [1.0, 1.5]])
        + runs("[SL]", [[4.0, 5.0], [6.0, 7.0]])
        + runs("[SL]", [[4.0, 5.0], [6.0, 7.0]], game="Pong"),
        reps=REPS,
        window=(100_000, 100_000),
    )
    pairs = list(dict.fromkeys((i.game, i.method, i.baseline) for i in found.improvements))
    assert pairs == [
        ("MsPacman", "A3CTB+SIL", "A3CTB+SIL, demos in D"),
        ("MsPacman", "A3CTB+SIL, demos in D", "A3CTB+SIL"),
        ("MsPacman", "[SL]", "A3CTB+SIL"),
        ("MsPacman", "[SL]", "A3CTB+SIL, demos in D"),
    ]
    sl = found.improvement("MsPacman", "[SL]", "A3CTB+SIL", "100k")
    assert (sl.probability, sl.ci_low, sl.ci_high) == (1.0, 1.0, 1.0)
    lines = estimate_table(found, steps=("100k",))
    assert lines[:3] == [
        "| game | method | seeds | 100k | 100k-100k |",
        "| --- | --- | --- | --- | --- |",
        "| MsPacman | A3CTB+SIL | 2 | 2.5 [2.0, 3.0] | 2.5 [2.0, 3.0] |",
    ]
    assert lines[-1] == "| Pong | [SL] | 2 | 6.0 [5.0, 7.0] | 6.0 [5.0, 7.0] |"
    table = improvement_table(found, steps=("0",))
    assert table[4] == (
        "| MsPacman | [SL] | A3CTB+SIL | 2 vs 2 | 1.00 [1.00, 1.00] | 1.00 [1.00, 1.00] |"
    )


def test_one_run_is_a_point_without_a_ci_in_the_tables():
    found = interval_estimates(
        runs("A3CTB+SIL", [[1.0, 2.0]]) + runs("[SL]", [[4.0, 5.0], [6.0, 7.0], [2.0]]),
        reps=REPS,
        window=(100_000, 100_000),
    )
    lines = estimate_table(found, steps=("0",))
    assert lines[2] == "| MsPacman | A3CTB+SIL | 1 | 1.0 (no CI) | 2.0 (no CI) |"
    # the third seed has no 100k test: that cell is over 2 seeds and says so
    assert lines[3] == "| MsPacman | [SL] | 3 | 4.0 [2.0, 6.0] | 6.0 [5.0, 7.0] (n=2) |"
    assert improvement_table(found, steps=())[2] == (
        "| MsPacman | [SL] | A3CTB+SIL | 2 vs 1 | 1.00 (no CI) |"
    )


def test_the_performance_profile_is_rliables_score_distribution():
    x = np.array([[1.0], [2.0], [3.0], [4.0]])
    taus = np.array([0.0, 1.0, 2.5, 4.0])
    np.testing.assert_allclose(score_distribution(x, taus), [1.0, 0.75, 0.5, 0.0])
    np.testing.assert_allclose(score_distribution(x, taus), library.score_distributions(x, taus))
    scores = seed_scores(runs("[SL]", [[0.0, 1.0], [0.0, 3.0]]) + runs("A3CTB+SIL", [[0.0, 2.0]]))
    profiles = performance_profiles(scores, "100k", reps=200, points=3)
    one, two = sorted(profiles, key=lambda p: p.n)
    assert (one.method, two.method) == ("A3CTB+SIL", "[SL]")
    np.testing.assert_array_equal(two.thresholds, [1.0, 2.0, 3.0])  # the game's scores there
    np.testing.assert_allclose(two.fraction, [0.5, 0.5, 0.0])
    np.testing.assert_allclose(one.fraction, [1.0, 0.0, 0.0])
    assert np.isnan(one.ci_low).all() and not np.isnan(two.ci_low).any()


COMMITTED = (
    "runs/MsPacman_baseline_s0",
    "runs/MsPacman_baseline_s1",
    "runs/MsPacman_baseline_demos_s0",
    "runs/MsPacman_sl_all_s0",
    "head_start/runs/MsPacman_sl_v_code_all_kl_decay_500k_s0",
    "head_start/runs/MsPacman_sl_v_code_all_kl_decay_500k_s1",
)


def test_the_command_regenerates_the_tables_and_figures_from_committed_runs(tmp_path, capsys):
    for name in COMMITTED:
        shutil.copytree(ROOT / "docs/results" / name, tmp_path / "runs" / Path(name).name)
    out = tmp_path / "stats"
    argv = ["--intervals", str(tmp_path / "runs"), "--out", str(out), "--reps", "500"]
    assert main(argv) == 0
    printed = capsys.readouterr().out.split()
    names = {
        "stats.csv",
        "probability_of_improvement.csv",
        "intervals.md",
        "iqm_curves.png",
        "iqm_MsPacman.png",
        "fig2_pretrain_all_iqm.png",
        "iqm_intervals.png",
        "probability_of_improvement.png",
        "performance_profile.png",
    }
    assert {Path(p).name for p in printed} == names == {p.name for p in out.iterdir()}
    with open(out / "stats.csv", newline="") as f:
        rows = {(r["method"], r["step"]): r for r in csv.DictReader(f)}
    base = rows["A3CTB+SIL", "100k"]  # two seeds: 503.243 and 606.053
    assert (base["game"], base["n"], base["iqm"]) == ("MsPacman", "2", "554.648")
    assert (base["ci_low"], base["ci_high"]) == ("503.243", "606.053")
    demos = rows["A3CTB+SIL, demos in D", "1M"]
    assert (demos["n"], demos["ci_low"], demos["ci_high"]) == ("1", "", "")
    mean = rows["A3CTB+SIL", "100k-1M"]
    s0 = np.loadtxt(tmp_path / "runs/MsPacman_baseline_s0/scores.csv", delimiter=",", skiprows=1)
    s1 = np.loadtxt(tmp_path / "runs/MsPacman_baseline_s1/scores.csv", delimiter=",", skiprows=1)
    expected = (s0[1:, 1].mean() + s1[1:, 1].mean()) / 2
    assert (mean["n"], float(mean["iqm"])) == ("2", pytest.approx(expected, abs=5e-4))
    # the same runs and seed: the same numbers to the digit
    first = (out / "stats.csv").read_text(), (out / "probability_of_improvement.csv").read_text()
    assert main([*argv[:-4], "--out", str(tmp_path / "again"), "--reps", "500"]) == 0
    again = tmp_path / "again"
    assert first == (
        (again / "stats.csv").read_text(),
        (again / "probability_of_improvement.csv").read_text(),
    )
