"""A method's seeds read together: their scores at a test, each seed's mean over its tests
from 100k, and the table row of their mean and range, on hand-made runs."""

from __future__ import annotations

from pathlib import Path

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.results_page import PublishedRun, collect_run, study_runs
from torchrl_saev.reporting.seed_summary import by_method, cell, seed_table


def collected(results: Path, name: str, seed: int, scores: dict[int, float]) -> PublishedRun:
    run = RunDir(results.parent / "made" / name)
    run.write_config(
        {
            "game": "MsPacman",
            "seed": seed,
            "algo": {"label": "A3CTB+SIL", "sil": {"enabled": True, "load_demos": False}},
            "pretrain": {"name": "none"},
            "transfer": {"name": "all"},
            "eval": {"steps": 25_000, "num_envs": 1},
        }
    )
    for step, score in scores.items():
        run.append_score(step, score, 10, step / 300)
    return PublishedRun(collect_run(run, results))


def test_seeds_at_a_test_their_means_and_the_table(tmp_path):
    results = tmp_path / "results"
    collected(results, "MsPacman_baseline_s0", 0, {0: 100.0, 100_160: 200.0, 200_000: 400.0})
    collected(results, "MsPacman_baseline_s1", 1, {0: 300.0, 100_000: 600.0, 200_000: 800.0})
    # a shorter run is not the study's: it stops before the game's last test
    collected(results, "MsPacman_baseline_s2", 2, {0: 50.0, 100_000: 70.0})
    runs = study_runs(results)
    assert [r.path.name for r in runs] == ["MsPacman_baseline_s0", "MsPacman_baseline_s1"]
    (group,) = by_method(runs)
    assert (group.game, group.method, group.seeds) == ("MsPacman", "A3CTB+SIL", 2)
    assert group.at("100k") == [200.0, 600.0]  # 100,160 prints as 100k
    assert group.means() == [300.0, 700.0]  # (200 + 400) / 2, (600 + 800) / 2
    assert seed_table([group], "MsPacman") == [
        "| method | seeds | 0 | 100k | 500k | 1M | mean 100k-200k |",
        "| --- | --- | --- | --- | --- | --- | --- |",
        "| A3CTB+SIL | 2 | 200 (100 to 300) | 400 (200 to 600) |  |  | 500 (300 to 700) |",
    ]


def test_a_cell_is_one_seed_or_the_mean_and_range():
    assert cell([]) == ""
    assert cell([1234.4]) == "1,234"
    assert cell([-20.5, -19.75, -18.0], digits=1) == "-19.4 (-20.5 to -18.0)"
