"""``python -m torchrl_saev.train +exp=smoke`` end to end on Pong, then ``resume=`` (a killed
run's resume: ``test_train_faults.py``)."""

from __future__ import annotations

import csv
import subprocess
import sys

import pytest

from torchrl_saev.checkpoint import load_checkpoint


def train(*overrides: str, cwd) -> None:
    cmd = [sys.executable, "-m", "torchrl_saev.train", *overrides]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]


def scores(run_dir) -> list[dict]:
    if not (run_dir / "scores.csv").exists():  # the first test may still be playing
        return []
    with open(run_dir / "scores.csv") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_smoke_run_then_resume(tmp_path):
    run_dir = tmp_path / "run"
    # the lr schedule is fixed at the start (optim.anneal_steps): annealed over the first
    # total_steps, the resumed steps past 1600 would train at lr 0
    train(
        "+exp=smoke",
        f"run_dir={run_dir}",
        "total_steps=1600",
        "eval.interval=800",
        "optim.anneal_steps=4000",
        "eval.video=true",
        cwd=tmp_path,
    )
    rows = scores(run_dir)
    assert [int(r["step"]) for r in rows] == [800, 1600]
    state = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert state["step"] == 1600
    assert state["config"]["algo"]["name"] == "a3ctb"
    assert state["updates"] == 1600 // 20
    first_weights = state["network"]["trunk.conv1.weight"].clone()

    train(f"resume={run_dir}", "total_steps=2400", cwd=tmp_path)
    rows = scores(run_dir)
    assert [int(r["step"]) for r in rows] == [800, 1600, 2400]
    state = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert state["step"] == 2400
    assert state["updates"] == 2400 // 20
    assert not state["network"]["trunk.conv1.weight"].equal(first_weights)
    assert (run_dir / "logs").is_dir()
    assert (run_dir / "scores.png").stat().st_size > 0
    # each test's first game, the resumed run's too (eval.video is kept on resume)
    videos = list((run_dir / "videos").iterdir())
    assert sorted(int(v.name.split("_")[1]) for v in videos) == [800, 1600, 2400]
    assert all(v.name.endswith(".mp4") and ".part" not in v.name for v in videos)
