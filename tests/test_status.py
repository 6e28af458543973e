"""``report --status``: each job's steps, last score, state and ETA, from its files alone."""

from __future__ import annotations

import os
import time

import pytest
import yaml

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.report import main as report_main
from torchrl_saev.reporting.status import format_status, sweep_status


def job(root, name, *, scores=(), speed=None, saved_ago=None, failed=False, seed=0, now=None):
    """A run directory as the trainer leaves it; ``speed`` = (step, steps/s) logged last,
    its checkpoint written ``saved_ago`` seconds before ``now`` (default: now)."""
    now = time.time() if now is None else now
    run = RunDir(root / name)
    run.path.mkdir(parents=True)
    config = {
        "game": "Pong",
        "seed": seed,
        "total_steps": 1000,
        "eval": {"interval": 200},
        "algo": {"label": "A3CTB+SIL"},
        "pretrain": {"name": "none"},
        "transfer": {"name": "all"},
        "logger": {"dir": str(run.logs)},
    }
    run.config.write_text(yaml.safe_dump(config))
    (run.path / ".hydra").mkdir()
    (run.path / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))  # Hydra's copy
    for step, score in scores:
        run.append_score(step, score, 1, 0.0)
    if speed is not None:
        path = run.logs / "train" / "scalars" / "train" / "steps_per_s.csv"
        path.parent.mkdir(parents=True)
        path.write_text(f"100,90.0\n{speed[0]},{speed[1]}\n{speed[0] + 5},")  # a cut last row
    if saved_ago is not None:
        run.checkpoint.parent.mkdir(parents=True)
        run.checkpoint.write_bytes(b"checkpoint")
        os.utime(run.checkpoint, (now - saved_ago, now - saved_ago))
    if failed:
        run.record_failure("Traceback (most recent call last): ...")
    return run


def test_each_state_steps_score_and_eta(tmp_path):
    now = time.time()
    job(
        tmp_path,
        "0_done",
        scores=[(0, -21.0), (1000, -15.0)],
        speed=(960, 50.0),
        saved_ago=5e5,
        now=now,
    )
    job(
        tmp_path,
        "1_running",
        scores=[(0, -21.0), (400, -20.0)],
        speed=(500, 50.0),
        saved_ago=3,
        now=now,
    )
    # two intervals of 200 steps at 50 steps/s is 8 s: a checkpoint 60 s old is late
    job(tmp_path, "2_stale", scores=[(0, -21.0)], speed=(300, 50.0), saved_ago=60, seed=1, now=now)
    job(
        tmp_path,
        "3_failed",
        scores=[(0, -21.0)],
        speed=(300, 50.0),
        saved_ago=60,
        failed=True,
        now=now,
    )
    job(tmp_path, "4_starting")
    jobs = {j.path.name: j for j in sweep_status([tmp_path], now=now)}
    assert sorted(jobs) == ["0_done", "1_running", "2_stale", "3_failed", "4_starting"]
    assert {name: j.state for name, j in jobs.items()} == {
        "0_done": "finished",
        "1_running": "running",
        "2_stale": "stale",
        "3_failed": "failed",
        "4_starting": "starting",
    }
    running = jobs["1_running"]
    assert (running.step, running.last_score, running.steps_per_s) == (500, -20.0, 50.0)
    assert running.eta_s == pytest.approx((1000 - 500) / 50.0)
    assert jobs["0_done"].step == 1000 and jobs["0_done"].eta_s is None
    assert jobs["4_starting"].last_score is None and jobs["4_starting"].step == 0
    assert (jobs["2_stale"].game, jobs["2_stale"].method, jobs["2_stale"].seed) == (
        "Pong",
        "A3CTB+SIL",
        1,
    )
    table = format_status(list(jobs.values())).splitlines()
    assert table[0].split() == [
        "job", "game", "method", "seed", "steps", "score", "steps/s", "state", "eta"
    ]  # fmt: skip
    assert table[2].split() == [
        "1_running", "Pong", "A3CTB+SIL", "0", "500/1k", "-20.0", "50", "running", "0h00m"
    ]  # fmt: skip
    assert table[-1] == "1 failed, 1 finished, 1 running, 1 stale, 1 starting"


def test_the_command_prints_the_table_and_names_a_bad_directory(tmp_path, capsys):
    job(tmp_path, "a", scores=[(0, -21.0)], speed=(300, 50.0), saved_ago=1)
    assert report_main(["--status", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "a  " in out and "running" in out
    assert report_main(["--status", str(tmp_path / "missing")]) == 2
    assert "missing: not a directory" in capsys.readouterr().err
