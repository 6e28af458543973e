"""What a resume may change, and the run-directory files it puts back to the checkpoint.

A resumed run is the same run continued: the keys that decide what is learned
(:data:`RUN_DEFINING`: the game, the algorithm, the network and env, the return
space, pre-training, the seed, the optimizer kind, the actors) must be those of
the stored run. The others (how long, where and how visibly it runs) may change;
each change is logged and appended to ``<run_dir>/resume_history.yaml``.

TorchRL 0.15's ``torchrl.checkpoint.resume_config`` merges ``key=value`` overrides over
a saved config as ``torchrl_saev.train`` does, but it accepts any override, reads the
config from its own checkpoint format and neither rebases a moved run's paths nor keeps
a history: this module's refusal of run-defining changes is what keeps a resumed run the
same run, so it stays.
"""

from __future__ import annotations

import copy
import logging
import os
import time
from pathlib import Path
from typing import Any

import yaml

from torchrl_saev.artefacts.checkpoint import atomic_write
from torchrl_saev.artefacts.run_dir import RunDir

log = logging.getLogger("torchrl_saev.train")

# keys that decide what is learned: refused on resume if they differ (a key under
# a prefix counts too). The others (total_steps, eval.*, logger.*, devices,
# collector.num_workers, checkpoint.*, demos.root / download, learning rate ...)
# may change and are recorded
RUN_DEFINING = (
    "game",
    "seed",
    "algo",  # A3C or A3CTB, SIL, transformed / clipped rewards
    "env",
    "loss.gamma",
    "loss.reward_shift",
    "pretrain",
    "transfer",
    "optim.kind",
    # the lr schedule's length is fixed when a run starts (a resume with another
    # total_steps keeps it): another one would be another run's learning rates
    "optim.anneal_steps",
    # A3C's k actors and t_max: how returns are formed. num_workers only packs the
    # actors into processes and may change
    "collector.num_actors",
    "collector.t_max",
)
# how SIL is scheduled beside A3C (a thread, or rounds between updates): the same
# algorithm; a run may go on in async mode after a deterministic start
SCHEDULING = ("algo.sil.mode",)
# what is measured, not what is trained: a resumed run may start or stop probing
MEASURING = ("transfer.probe",)
# set by resuming itself, never compared
_NOT_COMPARED = ("resume", "run_dir")


class ResumeError(ValueError):
    """A resume that would continue a run with settings that define another run."""


def _covered(key: str, prefixes: tuple[str, ...]) -> bool:
    return any(key == p or key.startswith(p + ".") for p in prefixes)


def flat_leaves(node: Any, prefix: str = "") -> dict[str, Any]:
    """``{"a.b": value}`` for every leaf of nested plain dicts (a list is a leaf)."""
    if isinstance(node, dict):
        out: dict[str, Any] = {}
        for key, value in node.items():
            out.update(flat_leaves(value, f"{prefix}{key}."))
        return out
    return {prefix[:-1]: node}


def changed_keys(stored: dict[str, Any], wanted: dict[str, Any]) -> dict[str, tuple]:
    """``{key: (stored value, wanted value)}`` for the leaves that differ."""
    keys = sorted(set(stored) | set(wanted))
    missing = "<absent>"
    return {
        k: (stored.get(k, missing), wanted.get(k, missing))
        for k in keys
        if stored.get(k, missing) != wanted.get(k, missing) and not _covered(k, _NOT_COMPARED)
    }


def same_run_changes(
    stored: dict[str, Any], wanted: dict[str, Any], where: str, stored_name: str
) -> dict[str, tuple]:
    """The changes from ``stored`` to ``wanted`` (flat leaves) that may be made on
    resume; raises :class:`ResumeError` naming every run-defining one."""
    changes = changed_keys(stored, wanted)
    game = changes.get("game")
    if game and all(isinstance(g, str) for g in game) and _same_game(*game):
        del changes["game"]  # another spelling of the same game
    refused = {
        k: v
        for k, v in changes.items()
        if _covered(k, RUN_DEFINING) and not _covered(k, SCHEDULING + MEASURING)
    }
    if refused:
        lines = "; ".join(
            f"{k}: {stored_name} {a!r}, this run {b!r}" for k, (a, b) in refused.items()
        )
        raise ResumeError(
            f"resume={where} cannot change the settings that define the run ({lines}); "
            "start a new run to change them"
        )
    return changes


def _same_game(a: str, b: str) -> bool:
    from torchrl_saev.envs import resolve_game

    try:
        return resolve_game(a) == resolve_game(b)
    except ValueError:  # an unknown name is not the stored game
        return False


def rebase_run_paths(stored: dict[str, Any], run_dir: str) -> dict[str, Any]:
    """A copy of the plain config ``stored`` with the paths inside its ``run_dir`` moved
    into ``run_dir``: a run directory copied or moved elsewhere writes its logs in its own
    ``logs/``."""
    old = Path(str(stored["run_dir"]))
    new = Path(run_dir)
    rebased = copy.deepcopy(stored)
    if old == new:
        return rebased
    for key, value in flat_leaves(stored).items():
        if key == "run_dir" or not isinstance(value, str):
            continue
        path = Path(value)
        if path == old or old in path.parents:
            *parents, leaf = key.split(".")
            node = rebased
            for part in parents:
                node = node[part]
            node[leaf] = str(new / path.relative_to(old))
    return rebased


def record_resume(run_dir: str | os.PathLike, changes: dict[str, tuple]) -> None:
    """Logs ``changes`` and appends them to ``<run_dir>/resume_history.yaml``."""
    for key, (old, new) in changes.items():
        log.info("resume: %s changed from %r to %r", key, old, new)
    path = RunDir(run_dir).resume_history
    history = yaml.safe_load(path.read_text()) if path.exists() else None
    history = (history or []) + [
        {
            "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "changed": {k: {"from": old, "to": new} for k, (old, new) in changes.items()},
        }
    ]
    text = yaml.safe_dump(history, sort_keys=False).encode()
    atomic_write(path, lambda f: f.write(text))


def _scalar_rows(path: Path) -> list[tuple[int, str]]:
    rows = []
    # a crash can cut the last line anywhere (even inside a number): only lines
    # with their newline count, and only if they parse
    for line in path.read_text(errors="replace").split("\n")[:-1]:
        step, _, value = line.partition(",")
        try:
            float(value)
            rows.append((int(step), value))
        except ValueError:
            continue
    return rows


def rewind_csv_logs(logger_dir: str | os.PathLike, step: int, keep_test_at_step: bool) -> None:
    """Cuts every ``<logger_dir>/**/scalars/**.csv`` (TorchRL's CSVLogger) back to rows of
    steps ``<= step``, as ``scores.csv`` is; ``test/*`` rows at ``step`` go too unless
    ``keep_test_at_step`` (the resumed run plays that test again and logs it anew)."""
    for scalars in sorted(Path(logger_dir).glob("**/scalars")):
        for path in sorted(scalars.rglob("*.csv")):
            is_test = path.relative_to(scalars).parts[0] == "test"
            limit = step - 1 if is_test and not keep_test_at_step else step
            body = "".join(f"{s},{v}\n" for s, v in _scalar_rows(path) if s <= limit).encode()
            if body != path.read_bytes():
                atomic_write(path, lambda f, body=body: f.write(body))
