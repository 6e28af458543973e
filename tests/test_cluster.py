"""Sweeps through the cluster launchers (conf/hydra/launcher/): submitit's local executor,
the SLURM launcher's code path without sbatch, and Ray on a local cluster."""

from __future__ import annotations

import csv
import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from torchrl_saev.cli import launchers
from torchrl_saev.reporting.status import sweep_status

REPO = Path(__file__).resolve().parents[1]
SMOKE = ["+exp=smoke", "seed=0", "total_steps=400", "eval.interval=400", "eval.steps=50"]


def test_a_missing_launcher_names_its_extra(monkeypatch):
    monkeypatch.setattr(launchers, "_installed", lambda module: False)
    assert launchers.launcher_problem(["-m", "hydra/launcher=ray"]) == (
        "hydra/launcher=ray needs hydra_ray_launcher: pip install -e '.[ray]' "
        "(or pip install 'torchrl_saev[ray]')"
    )
    assert "'.[slurm]'" in launchers.launcher_problem(["hydra/launcher=slurm"])
    assert launchers.launcher_problem(["hydra/launcher=basic", "seed=1"]) is None
    monkeypatch.setattr(launchers, "_installed", lambda module: True)
    assert launchers.launcher_problem(["hydra/launcher=ray"]) is None


def test_the_train_command_stops_with_that_message(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    # a module that is not installed stands in for the plugin
    code = (
        "import runpy, sys; from torchrl_saev.cli import launchers; "
        "launchers.LAUNCHERS['ray'] = ('hydra_plugins.not_installed_launcher', 'ray'); "
        "sys.argv = ['train', '-m', 'hydra/launcher=ray']; "
        "runpy.run_module('torchrl_saev.train', run_name='__main__')"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 1
    assert "hydra/launcher=ray needs not_installed_launcher: pip install -e '.[ray]'" in (
        proc.stderr
    )


def sweep_command(tmp_path, *overrides: str) -> tuple[list[str], dict[str, str]]:
    """The smoke sweep of fig1_baselines into ``<tmp_path>/sweep``, and its environment."""
    env = dict(os.environ, PYTHONPATH=str(REPO), TORCHRL_SAEV_CACHE=str(tmp_path / "cache"))
    cmd = [sys.executable, "-m", "torchrl_saev.train", "-m", "+sweep=fig1_baselines", *SMOKE]
    return [*cmd, f"hydra.sweep.dir={tmp_path / 'sweep'}", *overrides], env


def sweep(tmp_path, *overrides: str) -> subprocess.CompletedProcess:
    cmd, env = sweep_command(tmp_path, *overrides)
    return subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)


def score_steps(run_dir: Path) -> list[int]:
    with open(run_dir / "scores.csv") as f:
        return [int(row["step"]) for row in csv.DictReader(f)]


@pytest.mark.slow
@pytest.mark.skipif(
    importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is None,
    reason="hydra-submitit-launcher is not installed: pip install -e '.[slurm]'",
)
def test_the_smoke_sweep_runs_through_submitit_two_jobs_at_a_time(tmp_path):
    # two of the figure's four jobs: one batch of two at a time is what is tested, and each
    # job costs a process start-up and a smoke run (CI time)
    proc = sweep(
        tmp_path, "hydra/launcher=local", "hydra.sweeper.max_batch_size=2", "algo=a3c,a3ctb_sil"
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    jobs = sweep_status([tmp_path / "sweep"])
    assert sorted(job.method for job in jobs) == ["A3C", "A3CTB+SIL"]
    assert {job.state for job in jobs} == {"finished"}
    for job in jobs:
        assert score_steps(job.path) == [400], job.path
    # submitit's own logs of each job, as on a cluster
    assert len(list((tmp_path / "sweep" / ".submitit").glob("*/*_log.out"))) == 2


@pytest.mark.slow
@pytest.mark.skipif(
    importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is None,
    reason="Ray is not installed: pip install -e '.[ray]' (hydra-ray-launcher pins "
    "cloudpickle<3, so the dev install leaves it out)",
)
def test_two_smoke_jobs_on_a_local_ray_cluster(tmp_path):
    proc = sweep(
        tmp_path,
        "hydra/launcher=ray_cluster",
        "+hydra.launcher.ray.init.num_cpus=2",
        "hydra.launcher.ray.remote.num_cpus=1",
        "algo=a3c,a3ctb",
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    jobs = sweep_status([tmp_path / "sweep"])
    assert sorted(job.method for job in jobs) == ["A3C", "A3CTB"]
    assert {job.state for job in jobs} == {"finished"}


@pytest.mark.slow
@pytest.mark.skipif(
    importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is None,
    reason="hydra-submitit-launcher is not installed: pip install -e '.[slurm]'",
)
def test_a_preempted_job_is_requeued_and_continues_from_its_checkpoint(tmp_path):
    """submitit's preemption signal, as SLURM sends it: the launcher requeues the job and
    resume=auto continues it in its own run directory."""
    from submitit.local.local import LocalJobEnvironment

    sweep_dir = tmp_path / "sweep"
    overrides = ["algo=a3ctb", "total_steps=1600", "logger.log_interval=100"]
    cmd, env = sweep_command(tmp_path, *overrides, "hydra/launcher=local")
    proc = subprocess.Popen(
        cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    run_dir = sweep_dir / "0_Pong_a3ctb_none_all_s0"
    deadline = time.time() + 600
    while not (run_dir / "checkpoints" / "last.pt").exists():
        assert proc.poll() is None and time.time() < deadline, proc.stderr.read()[-3000:]
        time.sleep(0.2)
    # the local executor's job id is its controller's process id; the job runs in the
    # controller's child, which is where SLURM's signal lands
    (job_folder,) = [p for p in (sweep_dir / ".submitit").iterdir() if p.name.isdigit()]
    (task,) = psutil.Process(int(job_folder.name)).children()
    task.send_signal(LocalJobEnvironment._usr_sig())
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err[-4000:]
    assert score_steps(run_dir) == [400, 800, 1200, 1600]
    log = "".join(p.read_text() for p in (sweep_dir / ".submitit").rglob("*_log.*"))
    assert "resume=auto: continuing" in log
    logged = [
        int(float(line.split(",")[0]))
        for line in (run_dir / "logs/train/scalars/train/lr.csv").read_text().splitlines()
    ]
    assert logged == sorted(set(logged))  # no step counted twice
