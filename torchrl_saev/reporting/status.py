"""Where each job of a sweep stands: ``python -m torchrl_saev.report --status <sweep dir>``.

A job is a run directory (its ``config.yaml``). Its state:

- ``finished``: a testing score at ``total_steps`` or later is in ``scores.csv``;
- ``failed``: the run stopped on an error (``torchrl_saev.train`` wrote ``failed.txt``
  with the traceback; a resume that starts removes it);
- ``stale``: no checkpoint for longer than a testing interval takes at the job's last
  logged speed (with a margin): killed, preempted or hung;
- ``running``: otherwise (``starting`` before its first logged training window).

Steps done and steps/s come from the training log (TorchRL's CSV logger under
``logs/``), the last testing score from ``scores.csv``; nothing is loaded from the
checkpoints, so a sweep of many runs is read in a moment.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from torchrl_saev.artefacts.run_dir import RunDir, setting
from torchrl_saev.reporting.runs import (
    ReportError,
    format_steps,
    read_scores,
    run_config,
    run_identity,
)
from torchrl_saev.reporting.training_log import training_scalars

#: a checkpoint may be this many testing intervals late before the job counts as stale
STALE_MARGIN = 2.0


@dataclass(frozen=True)
class JobStatus:
    """One job: what it is, how far it got, and its state (see the module docstring)."""

    path: Path
    game: str
    method: str
    seed: int
    step: int
    total_steps: int
    last_score: float | None
    steps_per_s: float | None
    state: str
    eta_s: float | None


def job_status(run: RunDir, now: float | None = None) -> JobStatus:
    """The status of the job in ``run`` at time ``now`` (default: now)."""
    now = time.time() if now is None else now
    config = run_config(run)
    game, seed, method = run_identity(config, run.config)
    total = int(setting(config, "total_steps"))
    interval = int(setting(config, "eval.interval"))
    steps, scores = read_scores(run.scores) if run.scores.is_file() else ([], [])
    speeds = training_scalars(run, "train/steps_per_s")
    speed = speeds[-1] if speeds else None
    step = max([int(s) for s in steps] + ([speed[0]] if speed else []) + [0])
    rate = speed[1] if speed else None
    if len(steps) and steps[-1] >= total:
        state = "finished"
    elif run.failure.is_file():
        state = "failed"
    elif rate is None:
        state = "starting"
    else:
        saved = run.checkpoint.stat().st_mtime if run.checkpoint.is_file() else None
        allowed = STALE_MARGIN * interval / max(rate, 1e-9)
        state = "stale" if saved is not None and now - saved > allowed else "running"
    eta = (total - step) / rate if state == "running" and rate else None
    return JobStatus(
        path=run.path,
        game=game,
        method=method,
        seed=seed,
        step=step,
        total_steps=total,
        last_score=float(scores[-1]) if len(scores) else None,
        steps_per_s=rate,
        state=state,
        eta_s=eta,
    )


def sweep_status(paths: Iterable[str | Path], now: float | None = None) -> list[JobStatus]:
    """Every job under ``paths`` (directories holding a ``config.yaml`` of a run)."""
    jobs = []
    for root in map(Path, paths):
        if not root.is_dir():
            raise ReportError(f"{root}: not a directory")
        found = list(RunDir.find(root, scored=False))
        if not found:
            raise ReportError(f"{root}: no jobs found (no directory with {RunDir.CONFIG})")
        jobs += [job_status(run, now) for run in found]
    return jobs


def _duration(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "-"
    hours, minutes = divmod(int(seconds) // 60, 60)
    return f"{hours}h{minutes:02d}m"


def format_status(jobs: list[JobStatus]) -> str:
    """A plain-text table, one line per job, and a count per state."""
    rows = [("job", "game", "method", "seed", "steps", "score", "steps/s", "state", "eta")]
    for job in jobs:
        rows.append(
            (
                job.path.name,
                job.game,
                job.method,
                str(job.seed),
                f"{format_steps(job.step)}/{format_steps(job.total_steps)}",
                "-" if job.last_score is None else f"{job.last_score:.1f}",
                "-" if job.steps_per_s is None else f"{job.steps_per_s:.0f}",
                job.state,
                _duration(job.eta_s),
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)) for row in rows]
    counts: dict[str, int] = {}
    for job in jobs:
        counts[job.state] = counts.get(job.state, 0) + 1
    lines.append(", ".join(f"{n} {state}" for state, n in sorted(counts.items())))
    return "\n".join(line.rstrip() for line in lines)
