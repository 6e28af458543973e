"""Files of one training run: resolved config, testing-score CSV, checkpoints.

``<run_dir>/config.yaml``            the resolved config
``<run_dir>/scores.csv``             ``step,score,games,wall_time``, one row per testing score
``<run_dir>/scores.png``             the testing score against training steps so far
``<run_dir>/checkpoints/last.pt``    network, optimizer, counters (atomic)
``<run_dir>/checkpoints/memory``     the SIL memory of the last checkpoint (one file)
``<run_dir>/logs/``                  TorchRL logger output, CSV or TensorBoard (``logger.dir``)
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from torchrl_saev.checkpoint import atomic_write
from torchrl_saev.reporting.runs import SCORES_HEADER


class RunDir:
    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)  # created by the first write, not by reading a run

    @property
    def config(self) -> Path:
        return self.path / "config.yaml"

    @property
    def scores(self) -> Path:
        return self.path / "scores.csv"

    @property
    def checkpoint(self) -> Path:
        return self.path / "checkpoints" / "last.pt"

    @property
    def memory(self) -> Path:
        return self.path / "checkpoints" / "memory"

    def write_config(self, cfg: DictConfig) -> None:
        text = OmegaConf.to_yaml(cfg, resolve=True).encode()
        atomic_write(self.config, lambda f: f.write(text))

    def append_score(self, step: int, score: float, games: int, wall_time: float) -> None:
        new = not self.scores.exists()
        self.path.mkdir(parents=True, exist_ok=True)
        with open(self.scores, "a", newline="") as f:
            writer = csv.writer(f)
            if new:
                writer.writerow(SCORES_HEADER)
            writer.writerow([step, f"{score:.6g}", games, f"{wall_time:.1f}"])
            f.flush()
            os.fsync(f.fileno())

    def _score_rows(self) -> tuple[list[dict], list[dict]]:
        """All rows of ``scores.csv`` and the complete ones (a crash can cut the last short)."""
        if not self.scores.exists():
            return [], []
        with open(self.scores, newline="") as f:
            rows = list(csv.DictReader(f))
        return rows, [r for r in rows if None not in r.values()]

    def score_steps(self) -> list[int]:
        """The steps of the complete rows of ``scores.csv``."""
        return [int(r["step"]) for r in self._score_rows()[1]]

    def truncate_scores(self, step: int) -> None:
        """Drops rows written after ``step`` (a crash between a score and its checkpoint),
        and a last row a crash cut short."""
        rows, complete = self._score_rows()
        kept = [r for r in complete if int(r["step"]) <= step]
        if len(kept) == len(rows):
            return

        def write(f):
            lines = [",".join(SCORES_HEADER)] + [
                ",".join(r[k] for k in SCORES_HEADER) for r in kept
            ]
            f.write(("\n".join(lines) + "\n").encode())

        atomic_write(self.scores, write)
