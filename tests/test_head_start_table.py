"""The head-start candidates' tables: a collected candidate carries its probe, and the tables
show its scores, its speed and the probe's row nearest each test."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.head_start_table import candidate_tables, main, nearest_row
from torchrl_saev.reporting.results_page import collect_run
from torchrl_saev.reporting.runs import ReportError

PROBE_HEADER = "step,entropy,kl,demo_accuracy,eff_step_q05,eff_step_q50,eff_step_q95\n"


def candidate(root: Path, name: str, scores: dict[int, float], probe: str | None) -> RunDir:
    """A finished run of ``+sweep=head_start`` as the trainer leaves it."""
    run = RunDir(root / name)
    run.write_config(
        {
            "game": "MsPacman",
            "seed": 0,
            "algo": {"label": "A3CTB+SIL", "sil": {"enabled": True, "load_demos": True}},
            "pretrain": {"name": "sl_v_ae", "label": "[SL+V+AE]"},
            "transfer": {"name": "all", "demo_coeff": 1.0},
            "eval": {"steps": 25_000, "num_envs": 1},
        }
    )
    for step, score in scores.items():
        run.append_score(step, score, 40, step / 170)
    folder = run.logs / "train" / "scalars" / "train"
    folder.mkdir(parents=True)
    (folder / "steps_per_s.csv").write_text("10000,170\n20000,180\n30000,175\n")
    if probe is not None:
        run.head_start.write_text(PROBE_HEADER + probe)
    return run


@pytest.fixture
def collected(tmp_path) -> Path:
    probe = (
        "0,0.30,0.0,0.875,1e-3,1e-3,1e-3\n"
        "90000,0.50,0.020,0.800,1e-3,2e-3,3e-3\n"
        "100000,0.60,0.031,0.7812,1e-3,2e-3,3e-3\n"
        "110000,0.70,0.040,0.75,1e-3,2e-3,3e-3\n"
    )
    sweep = tmp_path / "sweep"
    into = tmp_path / "head_start"
    probed = candidate(
        sweep, "MsPacman_sl_v_ae_all_demo_decay_1m_s0", {0: 664.5, 100_160: 701.2}, probe
    )
    unprobed = candidate(
        sweep, "MsPacman_sl_v_ae_all_ms_floor_300k_s0", {0: 664.5, 100_160: 523.6}, None
    )
    for run in (probed, unprobed):
        collect_run(run, into)
    return into


def test_a_collected_candidate_carries_its_probe(collected):
    copy = collected / "runs" / "MsPacman_sl_v_ae_all_demo_decay_1m_s0"
    assert sorted(p.name for p in copy.iterdir()) == [
        "config.yaml",
        "head_start.csv",
        "scores.csv",
        "summary.yaml",
    ]
    assert yaml.safe_load((copy / "summary.yaml").read_text())["steps_per_s"] == 175.0


def test_the_tables_show_scores_speed_and_the_probe_nearest_each_test(collected, tmp_path):
    baseline = {0: 257.4, 100_160: 503.2, 200_000: 577.9}
    reference = collect_run(
        candidate(tmp_path / "study", "MsPacman_baseline_s0", baseline, None), tmp_path / "results"
    )
    text = candidate_tables(collected, [reference])
    lines = text.splitlines()
    assert "| run | 0 | 100k | agent steps/s |" in lines
    assert "| `MsPacman_sl_v_ae_all_demo_decay_1m_s0` | 664.5 | 701.2 | 175.0 |" in lines
    assert "| `MsPacman_sl_v_ae_all_ms_floor_300k_s0` | 664.5 | 523.6 | 175.0 |" in lines
    # a reference is cut at the candidates' last test (its 200k is not theirs)
    assert "| `MsPacman_baseline_s0` (its first 100k) | 257.4 | 503.2 | 175.0 |" in lines
    assert "| run (KL / demo accuracy / entropy) | 0 | 100k |" in lines
    # 100,160's nearest probe row is 100,000's; the unprobed candidate has no row
    assert (
        "| `MsPacman_sl_v_ae_all_demo_decay_1m_s0` | 0.000 / 0.875 / 0.300 "
        "| 0.031 / 0.781 / 0.600 |" in lines
    )
    assert sum("ms_floor_300k" in line for line in lines) == 1


def test_nearest_row():
    rows = [{"step": 0.0}, {"step": 10_000.0}, {"step": 20_000.0}]
    assert nearest_row(rows, 10_160) == {"step": 10_000.0}
    assert nearest_row(rows, 16_000) == {"step": 20_000.0}
    assert nearest_row([], 100) is None


def test_a_folder_without_candidates_is_said(tmp_path):
    with pytest.raises(ReportError, match="holds no run"):
        main([str(tmp_path)])
