"""Pre-trained networks reused across runs: the cache key, the cache file, its checks.

A pre-training is stored as ``<cache_dir>/<game>_<name>_<hash>.pt``, the hash that of
:meth:`PretrainJob.key` (every setting that decides the weights), so every run with the
same pre-training configuration reuses it. A cache file is checked before use and
pre-trained again when it is torn, another configuration's or of other shapes; jobs
sharing the cache claim an entry first (:mod:`~torchrl_saev.pretraining.claim`), so it is
pre-trained once.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import warnings
from pathlib import Path
from typing import Any

import torch

from torchrl_saev.checkpoint import CheckpointError, load_checkpoint, read_failure, save_checkpoint
from torchrl_saev.envs.games import minimal_action_set
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.pretraining.claim import claim
from torchrl_saev.pretraining.config import PretrainJob
from torchrl_saev.pretraining.loop import pretrain

log = logging.getLogger("torchrl_saev.pretrain")

#: Environment variable naming the cache root (pre-training checkpoints go to its ``pretrain/``).
CACHE_ENV = "TORCHRL_SAEV_CACHE"


def default_cache_dir() -> Path:
    """``$TORCHRL_SAEV_CACHE/pretrain``, else ``~/.cache/torchrl_saev/pretrain``."""
    env = os.environ.get(CACHE_ENV)
    base = Path(env).expanduser() if env else Path.home() / ".cache" / "torchrl_saev"
    return base / "pretrain"


def cache_path(job: PretrainJob) -> Path:
    """``<cache_dir>/<game>_<name>_<hash>.pt`` for this pre-training configuration."""
    root = job.settings.cache_dir or default_cache_dir()
    digest = hashlib.sha256(json.dumps(job.key(), sort_keys=True).encode()).hexdigest()
    return Path(root) / f"{job.game}_{job.settings.name}_{digest[:16]}.pt"


def _key_difference(stored: object, key: dict[str, Any]) -> str:
    if not isinstance(stored, dict):
        return f"is another configuration's (stored key {stored!r})"
    differ = sorted(k for k in {*stored, *key} if stored.get(k) != key.get(k))
    values = ", ".join(f"{k}: {stored.get(k)!r} != {key.get(k)!r}" for k in differ)
    return f"is another configuration's ({values})"


def _shape_problem(network: dict, job: PretrainJob) -> str | None:
    # a throw-away network for its shapes; forked RNG so checking leaves the seed's stream as is
    with torch.random.fork_rng(devices=[]):
        expected = make_a3c_modules(
            len(minimal_action_set(job.game)), job.input_size, job.frame_stack
        ).network.state_dict()
    for name, tensor in expected.items():
        stored = network.get(name)
        if not isinstance(stored, torch.Tensor) or stored.shape != tensor.shape:
            found = tuple(stored.shape) if isinstance(stored, torch.Tensor) else "missing"
            return f"has network layer {name!r} {found}, expected {tuple(tensor.shape)}"
    return None


def checkpoint_problem(path: Path, job: PretrainJob, *, check_key: bool) -> str | None:
    """Why the pre-training checkpoint at ``path`` cannot be used for ``job``, or None.

    The file must load, be pre-trained on ``job``'s game and hold a ``"network"`` whose
    layers have the shapes of ``job``'s network; with ``check_key`` its stored ``"key"``
    must also be :meth:`PretrainJob.key` of ``job`` (a cache file must be this configuration's,
    a user's ``pretrain.checkpoint`` may come from any pre-training).
    """
    try:
        state = load_checkpoint(path)
    except CheckpointError as err:
        return f"cannot be read as a checkpoint ({read_failure(err.__cause__ or err)})"
    if not isinstance(state, dict):
        return f"holds a {type(state).__name__}, not a checkpoint dict"
    if state.get("game") != job.game:
        return f"was pre-trained on {state.get('game')!r}, not {job.game!r}"
    if check_key and state.get("key") != job.key():
        return _key_difference(state.get("key"), job.key())
    network = state.get("network")
    if not isinstance(network, dict):
        return "has no 'network' weights"
    return _shape_problem(network, job)


def run_pretraining(job: PretrainJob) -> Path:
    """The pre-trained checkpoint for ``job``: ``settings.checkpoint`` when given, else the
    cached one of the same configuration, else a new pre-training stored in the cache.

    A cache file that does not pass :func:`checkpoint_problem` (torn, another
    configuration's or game's, other shapes) is pre-trained again with a warning naming
    it; a broken ``settings.checkpoint`` raises :class:`CheckpointError`, since it is
    the user's file.
    """
    given = job.settings.checkpoint
    if given:
        path = Path(given).expanduser()
        if not path.is_file():
            raise CheckpointError(f"pretrain.checkpoint={path} does not exist")
        problem = checkpoint_problem(path, job, check_key=False)
        if problem is not None:
            raise CheckpointError(f"pretrain.checkpoint={path} {problem}")
        return path
    cached = cache_path(job)
    # jobs of a sweep that need the same entry: one trains, the others wait and reuse
    with claim(cached):
        if cached.is_file():
            problem = checkpoint_problem(cached, job, check_key=True)
            if problem is None:
                log.info("reusing the cached pre-training %s", cached)
                return cached
            # save_checkpoint below replaces it atomically: it stays until a good one exists
            warnings.warn(
                f"pre-training cache {cached} {problem}; pre-training again", stacklevel=3
            )
        final = load_checkpoint(pretrain(job))
        # the cache keeps what transfer needs, not the optimizer, RNG and logger of this run
        for key in ("optimizer", "rng", "logger"):
            final.pop(key)
        save_checkpoint(final, cached)
    log.info("pre-trained checkpoint cached at %s", cached)
    return cached
