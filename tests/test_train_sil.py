"""``algo=a3ctb_sil +exp=smoke`` end to end: SIL rounds happen, are logged, survive a resume."""

from __future__ import annotations

import csv

import pytest
from train_runs import scores, train

from torchrl_saev.artefacts.checkpoint import load_checkpoint

SIL_SMOKE = [
    "+exp=smoke",
    "game=MsPacman",  # lives are lost within ~100 steps, so episodes reach D quickly
    "algo=a3ctb_sil",
    "algo.sil.min_size=256",
    "algo.sil.batch_size=32",
    "eval.interval=1000",
]


def logged(run_dir, name: str) -> list[float]:
    with open(run_dir / "logs" / "train" / "scalars" / "sil" / f"{name}.csv") as f:
        return [float(row[1]) for row in csv.reader(f)]


@pytest.mark.slow
def test_sil_smoke_interleaved_then_async_resume(tmp_path):
    run_dir = tmp_path / "run"
    train(
        *SIL_SMOKE,
        f"run_dir={run_dir}",
        "total_steps=2000",
        "algo.sil.mode=interleaved",
        "algo.sil.rounds_per_update=0.5",
        cwd=tmp_path,
    )
    rounds, size = logged(run_dir, "rounds"), logged(run_dir, "memory_size")
    assert rounds[-1] >= 1 and size[-1] >= 256
    assert logged(run_dir, "sample_ratio")[-1] > 0
    assert logged(run_dir, "demo_sample_share")[-1] == 0.0  # no demonstrations loaded
    state = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert state["sil"]["rounds"] >= rounds[-1]
    assert state["sil"]["samples"] == state["sil"]["rounds"] * 4 * 32
    assert (run_dir / "checkpoints" / "memory").exists()

    # the group choice only lets Hydra accept the override; the stored run's config is used
    resume = [f"resume={run_dir}", "total_steps=3000", "algo=a3ctb_sil", "algo.sil.mode=async"]
    train(*resume, cwd=tmp_path)
    assert [int(r["step"]) for r in scores(run_dir)] == [1000, 2000, 3000]
    resumed = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert resumed["config"]["algo"]["sil"]["mode"] == "async"
    assert resumed["sil"]["rounds"] > state["sil"]["rounds"]
    assert logged(run_dir, "memory_size")[-1] >= size[-1]  # D came back from the checkpoint
