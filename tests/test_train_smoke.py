"""``python -m torchrl_saev.train +exp=smoke`` end to end on Pong, then ``resume=``."""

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
    with open(run_dir / "scores.csv") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_smoke_run_then_resume(tmp_path):
    run_dir = tmp_path / "run"
    train("+exp=smoke", f"run_dir={run_dir}", "total_steps=1600", "eval.interval=800", cwd=tmp_path)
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
