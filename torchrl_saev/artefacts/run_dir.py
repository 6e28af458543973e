"""The layout of one run directory; every file name of it lives here.

``<run_dir>/config.yaml``            the resolved config
``<run_dir>/scores.csv``             ``step,score,games,wall_time``, one row per testing score
``<run_dir>/scores.png``             the testing score against training steps so far
``<run_dir>/checkpoints/last.pt``    network, optimizer, counters (atomic)
``<run_dir>/checkpoints/memory``     the SIL memory of the last checkpoint (one file)
``<run_dir>/logs/``                  TorchRL logger output, CSV or TensorBoard (``logger.dir``)
``<run_dir>/pretrain/last.pt``       the resumable pre-training checkpoint
``<run_dir>/pretrain/curves.png``    its loss terms and accuracy against updates
``<run_dir>/resume_history.yaml``    the settings each resume changed
``<run_dir>/failed.txt``             the traceback of the error that stopped the run
``<run_dir>/provenance.yaml``        each start's command, commit, machine and versions
``<run_dir>/head_start.csv``         the head-start measurements (``transfer.probe.interval``)
``<run_dir>/videos/``                ``step_<N>_score_<S>.mp4``: a test's first game (eval.video)
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import yaml

from torchrl_saev.artefacts.checkpoint import atomic_write

SCORES_HEADER = ("step", "score", "games", "wall_time")


class ConfigFileError(ValueError):
    """A run's ``config.yaml`` that cannot be read as a mapping of settings."""


def setting(config: Mapping[str, Any], key: str, default: Any = None) -> Any:
    """The value of the dotted ``key`` (``"algo.sil.enabled"``) in the nested ``config``,
    ``default`` where a part of the path is absent or the value is null."""
    node: Any = config
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return default
        node = node[part]
    return default if node is None else node


class RunDir:
    """One run directory: its files' paths and the writes of ``scores.csv``.

    Nothing is created by building one or reading a run; the first write creates
    the directory.
    """

    CONFIG = "config.yaml"
    SCORES = "scores.csv"

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    @property
    def config(self) -> Path:
        return self.path / self.CONFIG

    @property
    def scores(self) -> Path:
        return self.path / self.SCORES

    @property
    def scores_figure(self) -> Path:
        return self.path / "scores.png"

    @property
    def head_start(self) -> Path:
        return self.path / "head_start.csv"

    @property
    def checkpoint(self) -> Path:
        return self.path / "checkpoints" / "last.pt"

    @property
    def memory(self) -> Path:
        return self.path / "checkpoints" / "memory"

    @property
    def logs(self) -> Path:
        """The default ``logger.dir``."""
        return self.path / "logs"

    @property
    def pretrain_checkpoint(self) -> Path:
        return self.path / "pretrain" / "last.pt"

    @property
    def pretrain_curves(self) -> Path:
        return self.path / "pretrain" / "curves.png"

    @property
    def videos(self) -> Path:
        return self.path / "videos"

    def video(self, step: int, score: float) -> Path:
        """The video of step ``step``'s test, whose recorded game scored ``score``."""
        return self.videos / f"step_{step}_score_{score:g}.mp4"

    def video_draft(self, step: int) -> Path:
        """Where step ``step``'s video is written until the game is over."""
        return self.videos / f"step_{step}.part.mp4"

    def step_videos(self, step: int) -> list[Path]:
        """The finished videos of step ``step`` (a test played again replaces its own)."""
        return sorted(self.videos.glob(f"step_{step}_score_*.mp4"))

    @property
    def resume_history(self) -> Path:
        return self.path / "resume_history.yaml"

    @property
    def failure(self) -> Path:
        """``failed.txt``: the traceback of the error that stopped the run."""
        return self.path / "failed.txt"

    @property
    def provenance(self) -> Path:
        """``provenance.yaml``: one entry per start (:mod:`torchrl_saev.artefacts.provenance`)."""
        return self.path / "provenance.yaml"

    def record_failure(self, text: str) -> None:
        atomic_write(self.failure, lambda f: f.write(text.encode()))

    def is_run(self) -> bool:
        """Whether this directory holds a training run (its config and scores)."""
        return self.config.is_file() and self.scores.is_file()

    @classmethod
    def find(cls, root: str | os.PathLike, *, scored: bool = True) -> Iterator[RunDir]:
        """Every run directory under ``root`` (``root`` itself included), sorted: those with
        a ``config.yaml`` and, when ``scored``, a ``scores.csv``. Hydra's own copy of the
        config (``.hydra/config.yaml``) is not a run."""
        for config in sorted(Path(root).rglob(cls.CONFIG)):
            run = cls(config.parent)
            if ".hydra" not in run.path.parts and (run.scores.is_file() or not scored):
                yield run

    def write_config(self, config: Mapping[str, Any]) -> None:
        """Writes ``config``, resolved plain data (the commands convert Hydra's config
        once), to ``config.yaml``: the one writer of the file :meth:`read_config` reads."""
        text = yaml.safe_dump(dict(config), sort_keys=False, allow_unicode=True).encode()
        atomic_write(self.config, lambda f: f.write(text))

    def read_config(self) -> dict[str, Any]:
        """``config.yaml`` as plain data; :class:`ConfigFileError` naming the file when it
        is missing, not YAML or not a mapping."""
        try:
            config = yaml.safe_load(self.config.read_text())
        except FileNotFoundError as err:
            raise ConfigFileError(f"{self.config} does not exist") from err
        except (yaml.YAMLError, UnicodeDecodeError, ValueError) as err:
            raise ConfigFileError(f"{self.config}: cannot parse YAML ({err})") from err
        if not isinstance(config, dict):
            raise ConfigFileError(
                f"{self.config}: expected a mapping of settings, got {type(config).__name__}"
            )
        return config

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
