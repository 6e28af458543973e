"""A run killed (``kill -9``) resumes to its target as if it had never stopped: a SIL run
killed several times, twice in the middle of writing its checkpoint or its SIL memory,
and the smoke run, continued by the same command and then resumed past its target."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_resume import scalar_steps
from test_train_sil import SIL_SMOKE
from train_runs import scores, train

from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.replay.sil_memory import SILMemory

INTERVAL, TARGET = 400, 2000
# every atomic write waits this long before its rename (torchrl_saev/artefacts/checkpoint.py):
# a window in which the temp file exists and a kill lands mid-write
SLOW_WRITES = "1.5"


def start(run_dir, *overrides: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "torchrl_saev.train", *overrides]
    return subprocess.Popen(
        cmd,
        cwd=run_dir.parent,
        start_new_session=True,  # its own process group: the kill takes the actors too
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "TORCHRL_SAEV_SLOW_WRITES": SLOW_WRITES},
    )


def kill_when(proc: subprocess.Popen, ready, timeout: float = 300) -> None:
    try:
        deadline = time.time() + timeout
        while not ready():
            assert proc.poll() is None, "the run ended before it could be killed"
            assert time.time() < deadline, "the moment to kill never came"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def writing(folder, name: str):
    # atomic_write's temp file: .<name>.<random>.tmp, present until the rename
    return lambda: any(folder.glob(f".{name}.*.tmp"))


def training_for(run_dir, started: float, seconds: float):
    def ready() -> bool:
        rewritten = run_dir.joinpath("config.yaml").stat().st_mtime
        return rewritten > started and time.time() > rewritten + seconds

    return ready


@pytest.mark.slow
def test_a_run_killed_at_random_moments_resumes_to_its_target(tmp_path):
    rng = random.Random(0)
    run_dir = tmp_path / "run"
    checkpoints = run_dir / "checkpoints"
    settings = [*SIL_SMOKE, f"eval.interval={INTERVAL}", f"total_steps={TARGET}"]
    settings += ["eval.steps=100", "logger.log_interval=100", "algo.sil.capacity=5000"]
    checkpoint = checkpoints / "last.pt"

    def after_first_checkpoint(moment):
        return lambda: checkpoint.exists() and moment()

    # 1: while the SIL memory of a later checkpoint is written (the first one's
    # memory is written before any checkpoint, and a run without one restarts)
    kill_when(
        start(run_dir, *settings, f"run_dir={run_dir}"),
        after_first_checkpoint(writing(checkpoints, "memory")),
    )
    resume = [f"resume={run_dir}", f"total_steps={TARGET}"]
    # 2: while the checkpoint itself is written
    kill_when(start(run_dir, *resume), writing(checkpoints, "last.pt"))
    # 3: at a seeded random moment of training (timed from train()'s rewrite of
    # config.yaml: the start-up before it has nothing to interrupt)
    started = run_dir.joinpath("config.yaml").stat().st_mtime
    proc = start(run_dir, *resume)
    kill_when(proc, training_for(run_dir, started, rng.uniform(0.0, 10.0)))
    train(*resume, cwd=tmp_path)

    steps = [int(r["step"]) for r in scores(run_dir)]
    assert steps == list(range(INTERVAL, TARGET + 1, INTERVAL))
    state = load_checkpoint(checkpoint)
    assert state["step"] == TARGET
    for path in (run_dir / "logs").rglob("scalars/**/*.csv"):
        logged = scalar_steps(path)
        assert logged == sorted(set(logged)), f"{path}: {logged}"
    test_steps = scalar_steps(run_dir / "logs" / "train" / "scalars" / "test" / "score.csv")
    assert test_steps == steps
    cfg = state["config"]
    memory = SILMemory(capacity=5000, frame_stack=cfg["env"]["frame_stack"])
    memory.load(checkpoints / "memory")
    assert len(memory) >= 256


@pytest.mark.slow
def test_a_killed_smoke_run_continues_with_the_same_command_then_resumes_further(tmp_path):
    """``+exp=smoke`` end to end on Pong, as a requeued or relaunched sweep job: killed
    after its first checkpoint, the same command (``resume=auto``) continues it; then
    ``resume=<dir>`` trains it past its first target, its schedule and videos kept."""
    run_dir = tmp_path / "run"
    command = [
        "+exp=smoke",
        f"run_dir={run_dir}",
        "resume=auto",
        "total_steps=1600",
        "eval.interval=400",
        "eval.steps=100",
        "logger.log_interval=100",
        # the lr schedule is fixed at the start: annealed over the first total_steps, the
        # resumed steps past 1600 would train at lr 0
        "optim.anneal_steps=4000",
        "eval.video=true",
    ]
    checkpoint = run_dir / "checkpoints" / "last.pt"
    kill_when(start(run_dir, *command), checkpoint.exists)  # killed after its first checkpoint
    killed_at = load_checkpoint(checkpoint)["step"]
    assert 400 <= killed_at < 1600
    train(*command, cwd=tmp_path)
    assert [int(r["step"]) for r in scores(run_dir)] == [400, 800, 1200, 1600]
    state = load_checkpoint(checkpoint)
    assert state["step"] == 1600
    assert state["config"]["algo"]["name"] == "a3ctb"
    assert state["updates"] == 1600 // 20
    first_weights = state["network"]["trunk.conv1.weight"].clone()
    assert not list(checkpoint.parent.glob(".*.tmp"))  # a write the kill cut short is gone

    train(f"resume={run_dir}", "total_steps=2400", cwd=tmp_path)
    steps = [int(r["step"]) for r in scores(run_dir)]
    assert steps == [400, 800, 1200, 1600, 2000, 2400]
    state = load_checkpoint(checkpoint)
    assert state["step"] == 2400
    assert state["updates"] == 2400 // 20
    assert not state["network"]["trunk.conv1.weight"].equal(first_weights)
    logged = scalar_steps(run_dir / "logs" / "train" / "scalars" / "train" / "lr.csv")
    assert logged == sorted(set(logged))  # no step counted twice
    assert (run_dir / "scores.png").stat().st_size > 0
    # each test's first game, once, the replayed and the resumed runs' too
    videos = list((run_dir / "videos").iterdir())
    assert sorted(int(v.name.split("_")[1]) for v in videos) == steps
    assert all(v.name.endswith(".mp4") and ".part" not in v.name for v in videos)


def live_members(group: int) -> list[int]:
    """The processes of process group ``group`` that still run (Linux's /proc): not
    zombies, and not exiting (an exiting process's address space, so its command line, is
    gone before it turns zombie; under load that can outlast the parent's exit)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if fields[0] != "Z" and int(fields[2]) == group:
                if (stat.parent / "cmdline").read_bytes():
                    members.append(int(stat.parent.name))
        except OSError:  # it ended while we looked
            continue
    return members


def command_lines(pids: list[int]) -> list[str]:
    """What each of ``pids`` runs, for an assertion's message."""
    lines = []
    for pid in pids:
        try:
            lines.append(Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode())
        except OSError:
            lines.append(f"{pid} (ended)")
    return lines


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
def test_sigterm_ends_the_run_with_its_actors_and_the_same_command_continues_it(tmp_path):
    """A scheduler's stop signals the command alone: it exits with 143 having shut its
    collector's workers and testing process down (Python's default would leave them
    running), and ``resume=auto`` continues from the last checkpoint."""
    run_dir = tmp_path / "run"
    command = [
        "+exp=smoke",
        f"run_dir={run_dir}",
        "resume=auto",
        "total_steps=1200",
        "eval.interval=400",
        "eval.steps=100",
        "logger.log_interval=100",
        "optim.anneal_steps=4000",
    ]
    checkpoint = run_dir / "checkpoints" / "last.pt"
    proc = start(run_dir, *command)
    deadline = time.time() + 300
    while not checkpoint.exists():
        assert proc.poll() is None, "the run ended before its first checkpoint"
        assert time.time() < deadline, "no checkpoint came"
        time.sleep(0.05)
    assert live_members(proc.pid), "the run's process group is empty before the signal"
    proc.send_signal(signal.SIGTERM)
    try:
        assert proc.wait(timeout=120) == 143
        left = live_members(proc.pid)
        assert left == [], command_lines(left)
    finally:
        if live_members(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    assert load_checkpoint(checkpoint)["step"] < 1200
    train(*command, cwd=tmp_path)
    assert [int(r["step"]) for r in scores(run_dir)] == [400, 800, 1200]
