"""Reading run directories written by ``python -m torchrl_saev.train``.

A run directory holds ``config.yaml`` (the resolved config) and ``scores.csv``
(``step,score,games,wall_time``: the testing score at agent step ``step``). A run still in
progress has fewer rows; it is read as far as it goes.
"""

from __future__ import annotations

import csv
import io
import math
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from torchrl_saev.artefacts.run_dir import SCORES_HEADER, ConfigFileError, RunDir, setting
from torchrl_saev.envs.games import UnknownGameError, resolve_game

# The paper's order of methods (Figures 1-3); methods not listed are sorted after these.
METHOD_ORDER = (
    "A3C",
    "A3CTB",
    "A3C+SIL",
    "A3CTB+SIL",
    "A3C+SIL, demos in D",
    "A3CTB+SIL, demos in D",
    "[SL]",
    "[SL+V]",
    "[SL+V+AE]",
    "[SL] no fc",
    "[SL+V] no fc",
    "[SL+V+AE] no fc",
    "[AE]",
)


class ReportError(Exception):
    """A directory with no runs, or a run whose files cannot be read (names the file)."""


@dataclass(frozen=True)
class Run:
    """One training run: where it is, what it is, and its testing scores so far."""

    path: Path
    game: str
    seed: int
    method: str
    steps: np.ndarray  # int64 [N], strictly increasing
    scores: np.ndarray  # float64 [N]

    @property
    def has_data(self) -> bool:
        return self.steps.size > 0


def method_label(
    algo_label: str,
    pretrain_name: str,
    pretrain_label: str | None,
    transfer_name: str,
    demos_in_memory: bool | None = None,
    head_start: str = "",
) -> str:
    """The paper's name of a method.

    Without pre-training it is the algorithm (``"A3CTB+SIL"``); with pre-training it is the
    pre-training label, plus ``" no fc"`` when fc2/fc3 are not transferred (``"[SL] no fc"``).
    ``[AE]`` never trains fc2/fc3, so the paper names it without ``" no fc"``.
    ``demos_in_memory`` (``None``: no SIL memory) marks what differs from the paper: the
    demonstrations in D without pre-training (``", demos in D"``), or a pre-trained run
    whose D starts empty (``", D empty"``). ``head_start`` (:func:`head_start_label`) names
    the ``transfer.*`` options beyond the paper that are on (``"[SL] + KL 1 to 0 over 1M"``),
    so that such a run is never averaged with the paper's method as another seed of it.
    """
    if pretrain_name == "none":
        label = f"{algo_label}, demos in D" if demos_in_memory else algo_label
    elif not pretrain_label:
        raise ReportError(f"pre-training {pretrain_name!r} has no label (pretrain.label)")
    else:
        label = pretrain_label
        if transfer_name == "no_fc" and pretrain_name != "ae":
            label = f"{pretrain_label} no fc"
        if demos_in_memory is False:
            label = f"{label}, D empty"
    return f"{label} + {head_start}" if head_start else label


def _annealed_label(name: str, coeff: float, decay_steps: int | None) -> str:
    if decay_steps is None:
        return f"{name} {coeff:g}"
    return f"{name} {coeff:g} to 0 over {format_steps(decay_steps)}"


def head_start_label(transfer: Mapping[str, Any]) -> str:
    """The ``transfer.*`` options beyond the paper (``HeadStartConfig``) that a run's
    ``transfer`` settings turn on, in short (``"KL 1 to 0 over 1M"``); ``""`` for the
    paper's method, and for configs written before the options existed."""
    get = transfer.get
    parts = []
    if get("critic_warmup"):
        parts.append(f"critic warm-up {format_steps(get('critic_warmup'))}")
    if get("kl_coeff"):
        if get("kl_target") is not None:
            parts.append(f"KL held at {get('kl_target'):g}")
        else:
            parts.append(_annealed_label("KL", get("kl_coeff"), get("kl_decay_steps")))
    if get("lr_scale", 1.0) != 1.0 and get("lr_scale_steps"):
        parts.append(f"lr x{get('lr_scale'):g} for {format_steps(get('lr_scale_steps'))}")
    if get("hold_square_avg_steps"):
        parts.append(f"mean square held {format_steps(get('hold_square_avg_steps'))}")
    if get("square_avg_floor_steps"):
        parts.append(f"mean-square floor over {format_steps(get('square_avg_floor_steps'))}")
    if get("demo_coeff"):
        parts.append(_annealed_label("demo NLL", get("demo_coeff"), get("demo_decay_steps")))
    return ", ".join(parts)


def method_sort_key(method: str) -> tuple[int, str]:
    """Sorts methods in the paper's order, unknown ones alphabetically after."""
    if method in METHOD_ORDER:
        return (METHOD_ORDER.index(method), "")
    return (len(METHOD_ORDER), method)


def markdown_row(cells: Iterable[object]) -> str:
    """One row of a markdown table: ``| a | b |``."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def format_steps(step: float) -> str:
    """``1000000 -> "1M"``, ``2500000 -> "2.5M"``, ``500000 -> "500k"``, ``20 -> "20"``."""
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(step) >= scale:
            return f"{step / scale:.3g}{suffix}"
    return f"{step:.3g}"


def read_scalar(path: Path) -> list[tuple[int, float]]:
    """The complete ``step,value`` rows of a TorchRL CSV scalar file (none if it is absent)."""
    if not path.is_file():
        return []
    rows = []
    with open(path, newline="") as f:
        for row in csv.reader(f):
            try:
                rows.append((int(float(row[0])), float(row[1])))
            except (ValueError, IndexError):  # a row a kill cut short
                continue
    return rows


def _canonical_game(name: str) -> str:
    # "Pong" and "PongNoFrameskip-v4" are the same game and must share a panel.
    try:
        return resolve_game(name)
    except UnknownGameError:
        return name


def _select(config: Mapping[str, Any], key: str, path: Path, *, required: bool = True):
    value = setting(config, key)
    if required and value is None:
        raise ReportError(f"{path}: missing key {key!r}")
    return value


def run_config(run: RunDir) -> dict[str, Any]:
    """The run's ``config.yaml``; a :class:`ReportError` naming it when it is broken."""
    try:
        return run.read_config()
    except ConfigFileError as err:
        raise ReportError(str(err)) from err


def read_config(path: Path) -> tuple[str, int, str]:
    """``(game, seed, method label)`` from a run's ``config.yaml`` at ``path``."""
    return run_identity(run_config(RunDir(path.parent)), path)


def run_identity(config: Mapping[str, Any], path: Path) -> tuple[str, int, str]:
    """``(game, seed, method label)`` of a run's config, read from ``path``."""
    game = _canonical_game(str(_select(config, "game", path)))
    seed = _select(config, "seed", path)
    if not isinstance(seed, int):
        raise ReportError(f"{path}: seed must be an integer, got {seed!r}")
    pretrain_name = str(_select(config, "pretrain.name", path, required=False) or "none")
    label = method_label(
        algo_label=str(_select(config, "algo.label", path)),
        pretrain_name=pretrain_name,
        pretrain_label=_select(config, "pretrain.label", path, required=False),
        transfer_name=str(_select(config, "transfer.name", path, required=False) or "all"),
        demos_in_memory=_demos_in_memory(config),
        head_start=head_start_label(setting(config, "transfer", default={})),
    )
    return game, seed, label


def testing_protocol(paths: Iterable[Path]) -> str:
    """How the runs in ``paths`` measured their testing scores, e.g. ``"testing: 25,000-step
    tests on 1 env"`` (the paper's is 125,000 steps on 1 env): every figure says it, since
    shorter tests give noisier scores."""
    protocols = set()
    for path in paths:
        config = run_config(RunDir(path))
        steps = setting(config, "eval.steps")
        envs = setting(config, "eval.num_envs", default=1)
        if steps is not None:
            protocols.add((int(steps), int(envs)))
    described = [f"{s:,}-step tests on {n} env{'s' if n > 1 else ''}" for s, n in sorted(protocols)]
    return "testing: " + "; ".join(described) if described else ""


def _demos_in_memory(config: Mapping[str, Any]) -> bool | None:
    if not setting(config, "algo.sil.enabled", default=False):
        return None
    return bool(setting(config, "algo.sil.load_demos", default=False))


def _number(text: str, path: Path, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ReportError(f"{path}, line {line}: {column}={text!r} is not a number") from None
    if not math.isfinite(value):
        raise ReportError(f"{path}, line {line}: {column}={text!r} is not finite")
    return value


def read_scores(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, scores)`` from a ``scores.csv``; raises ``ReportError`` naming the file."""
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as err:
        raise ReportError(
            f"{path}: not a text file (byte {err.object[err.start]:#04x} at offset {err.start} "
            "is not UTF-8)"
        ) from None
    except OSError as err:
        raise ReportError(f"{path}: cannot be read ({err.strerror})") from None
    # NUL is valid UTF-8 but never in a CSV we wrote: a torn or overwritten file
    nul = text.find("\x00")
    if nul >= 0:
        raise ReportError(f"{path}: not a text file (NUL byte at offset {nul})")
    rows = list(csv.reader(io.StringIO(text, newline="")))
    if not rows or tuple(c.strip() for c in rows[0]) != SCORES_HEADER:
        found = rows[0] if rows else "an empty file"
        raise ReportError(f"{path}: header must be {','.join(SCORES_HEADER)}, found {found}")
    steps, scores = [], []
    for line, row in enumerate(rows[1:], start=2):
        if not row:  # a trailing blank line
            continue
        if len(row) != len(SCORES_HEADER):
            raise ReportError(
                f"{path}, line {line}: expected {len(SCORES_HEADER)} columns, got {len(row)}"
            )
        step = _number(row[0], path, line, "step")
        if steps and step <= steps[-1]:
            raise ReportError(
                f"{path}, line {line}: step {step:g} does not increase (previous {steps[-1]:g})"
            )
        steps.append(step)
        scores.append(_number(row[1], path, line, "score"))
    return np.asarray(steps, dtype=np.int64), np.asarray(scores, dtype=np.float64)


def load_run(run_dir: Path) -> Run:
    """Reads one run directory."""
    run = RunDir(run_dir)
    game, seed, method = read_config(run.config)
    steps, scores = read_scores(run.scores)
    return Run(path=run.path, game=game, seed=seed, method=method, steps=steps, scores=scores)


def find_runs(paths: Iterable[str | Path]) -> list[Run]:
    """Every run (a directory with ``config.yaml`` and ``scores.csv``) under ``paths``.

    Raises:
        ReportError: for a path that does not exist or holds no run, or an unreadable run.
    """
    run_dirs: dict[Path, None] = {}  # ordered set: a sweep and a run inside it count once
    for root in map(Path, paths):
        if not root.is_dir():
            raise ReportError(f"{root}: not a directory")
        found = [run.path for run in RunDir.find(root)]
        if not found:
            raise ReportError(
                f"{root}: no runs found (no directory with {RunDir.CONFIG} and {RunDir.SCORES})"
            )
        run_dirs.update((d.resolve(), None) for d in found)
    return one_run_per_seed([load_run(d) for d in run_dirs])


def _extends(longer: Run, shorter: Run) -> bool:
    """True when ``shorter``'s testing rows are the first rows of ``longer``'s."""
    n = shorter.steps.size
    return (
        longer.steps.size >= n
        and np.array_equal(longer.steps[:n], shorter.steps)
        and np.array_equal(longer.scores[:n], shorter.scores)
    )


def one_run_per_seed(runs: list[Run]) -> list[Run]:
    """``runs`` with at most one run with data per ``(game, method, seed)``.

    A mean over seeds must not count one seed twice. Two runs of the same game, method and
    seed are the same run when one's testing rows are the start of the other's (a copy of a
    run directory that was then resumed, or a backup taken earlier): only the longer is kept,
    with a warning naming the one left out. Any other pair is an error naming both, since
    which one is meant cannot be guessed. Runs without a testing score yet are kept (the
    report lists them as skipped).
    """
    kept: dict[tuple[str, str, int], Run] = {}
    dropped: set[Path] = set()
    for run in sorted((r for r in runs if r.has_data), key=lambda r: -r.steps.size):
        key = (run.game, run.method, run.seed)
        other = kept.get(key)
        if other is None:
            kept[key] = run
        elif _extends(other, run):
            warnings.warn(
                f"{run.path}: leaving it out, its scores are the start of {other.path} "
                f"(same {run.game} {run.method} seed {run.seed})",
                stacklevel=2,
            )
            dropped.add(run.path)
        else:
            raise ReportError(
                f"two {run.game} {run.method} runs of seed {run.seed}: {other.path} and "
                f"{run.path}; remove one, or give them different seeds"
            )
    return [r for r in runs if r.path not in dropped]
