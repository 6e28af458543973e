"""``python -m torchrl_saev.train`` in a subprocess, and the ``scores.csv`` it writes
(shared by the end-to-end tests)."""

from __future__ import annotations

import csv
import subprocess
import sys


def train(*overrides: str, cwd) -> None:
    cmd = [sys.executable, "-m", "torchrl_saev.train", *overrides]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]


def scores(run_dir) -> list[dict]:
    if not (run_dir / "scores.csv").exists():  # the first test may still be playing
        return []
    with open(run_dir / "scores.csv") as f:
        return list(csv.DictReader(f))
