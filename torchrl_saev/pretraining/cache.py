"""Pre-trained networks reused across runs: the cache key, the cache file, its checks.

A pre-training is stored as ``<cache_dir>/<game>_<name>_<hash>.pt``, the hash that of
:meth:`PretrainJob.key` (every setting that decides the weights), so every run with the
same pre-training configuration reuses it. It carries the digest of its content
(:mod:`~torchrl_saev.artefacts.checkpoint_digest`). A cache file is checked before use
and pre-trained again when it is torn or changed, another configuration's or of other
shapes; jobs sharing the cache claim an entry first
(:mod:`~torchrl_saev.pretraining.claim`), so it is pre-trained once.
"""

from __future__ import annotations

import logging
import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch

import torchrl_saev.pretraining.published as published
from torchrl_saev.artefacts.checkpoint import CheckpointError, load_checkpoint, read_failure
from torchrl_saev.artefacts.checkpoint_digest import (
    check_digest,
    read_verified,
    save_with_digest,
)
from torchrl_saev.envs.games import minimal_action_set
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.pretraining.claim import claim
from torchrl_saev.pretraining.config import PretrainJob, key_digest
from torchrl_saev.pretraining.loop import pretrain
from torchrl_saev.pretraining.transfer import stored_return_space
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.settings.user_cache import user_cache_root

log = logging.getLogger("torchrl_saev.pretrain")

#: Environment variable naming the cache root (pre-training checkpoints go to its ``pretrain/``).
CACHE_ENV = "TORCHRL_SAEV_CACHE"


def default_cache_dir() -> Path:
    """``$TORCHRL_SAEV_CACHE/pretrain``, else ``pretrain`` under :func:`user_cache_root`."""
    env = os.environ.get(CACHE_ENV)
    base = Path(env).expanduser() if env else user_cache_root()
    return base / "pretrain"


def cache_path(job: PretrainJob) -> Path:
    """``<cache_dir>/<game>_<name>_<hash>.pt`` for this pre-training configuration."""
    root = job.settings.cache_dir or default_cache_dir()
    return Path(root) / f"{job.game}_{job.settings.name}_{key_digest(job.key())}.pt"


def _key_difference(stored: object, key: dict[str, Any]) -> str:
    if not isinstance(stored, dict):
        return f"is another configuration's (stored key {stored!r})"
    differ = sorted(k for k in {*stored, *key} if stored.get(k) != key.get(k))
    values = ", ".join(f"{k}: {stored.get(k)!r} != {key.get(k)!r}" for k in differ)
    return f"is another configuration's ({values})"


def _shape_problem(network: dict, game: str, input_size: int, frame_stack: int) -> str | None:
    # a throw-away network for its shapes; forked RNG so checking leaves the seed's stream as is
    with torch.random.fork_rng(devices=[]):
        expected = make_a3c_modules(
            len(minimal_action_set(game)), input_size, frame_stack
        ).network.state_dict()
    for name, tensor in expected.items():
        stored = network.get(name)
        if not isinstance(stored, torch.Tensor) or stored.shape != tensor.shape:
            found = tuple(stored.shape) if isinstance(stored, torch.Tensor) else "missing"
            return f"has network layer {name!r} {found}, expected {tuple(tensor.shape)}"
    return None


def _space_problem(state: Mapping[str, Any], space: ReturnSpace) -> str | None:
    trained = stored_return_space(state)
    if trained is not None and trained != space:
        return (
            f"has a value head trained on {trained.describe()}, this run's learner uses "
            f"{space.describe()}"
        )
    return None


def _read(path: Path, *, vouched: bool = False) -> dict | str:
    """The checkpoint at ``path``, or why it is none: it does not load, or its content is
    not the one its digest records (``vouched``: its manifest's sha256 matched, see
    :func:`~torchrl_saev.artefacts.checkpoint_digest.check_digest`)."""
    try:
        state = load_checkpoint(path)
    except CheckpointError as err:
        return f"cannot be read as a checkpoint ({read_failure(err.__cause__ or err)})"
    if not isinstance(state, dict):
        return f"holds a {type(state).__name__}, not a checkpoint dict"
    return check_digest(state, path, vouched=vouched) or state


def _state_problem(state: dict, game: str, input_size: int, frame_stack: int) -> str | None:
    if state.get("game") != game:
        return f"was pre-trained on {state.get('game')!r}, not {game!r}"
    network = state.get("network")
    if not isinstance(network, dict):
        return "has no 'network' weights"
    size = state.get("input_size", input_size)
    if size != input_size:  # 84 and 88 give conv layers of the same shapes
        return f"was pre-trained on {size}x{size} inputs, this run's are {input_size}x{input_size}"
    return _shape_problem(network, game, input_size, frame_stack)


def given_checkpoint_problem(
    path: Path, game: str, input_size: int, frame_stack: int, space: ReturnSpace
) -> str | None:
    """Why the file ``path`` cannot start a run of ``game`` whose learner uses the return
    space ``space``, or None: a published network whose sha256 is not its manifest's
    (:func:`~torchrl_saev.pretraining.published.digest_problem`), a file that does not
    load or whose content is not the one its digest records, another game's, layers of
    other shapes than the network for ``input_size`` and ``frame_stack``, or a value head
    trained on another return space."""
    problem = published.digest_problem(path)
    if problem is not None:
        return problem
    state = _read(path, vouched=published.listing(path) is not None)
    if isinstance(state, str):
        return state
    return _state_problem(state, game, input_size, frame_stack) or _space_problem(state, space)


def checkpoint_problem(path: Path, job: PretrainJob, *, check_key: bool) -> str | None:
    """Why the pre-training checkpoint at ``path`` cannot be used for ``job``, or None.

    With ``check_key`` (a cache file) it must load, hold the content its digest records,
    be of ``job``'s configuration (its stored ``"key"`` is :meth:`PretrainJob.key`) and
    game, and hold a ``"network"`` of ``job``'s shapes. Without it (a user's
    ``pretrain.checkpoint``, which may come from any pre-training):
    :func:`given_checkpoint_problem`.
    """
    if not check_key:
        return given_checkpoint_problem(
            path, job.game, job.input_size, job.frame_stack, job.return_space
        )
    state = _read(path)
    if isinstance(state, str):
        return state
    if state.get("game") == job.game and state.get("key") != job.key():
        return _key_difference(state.get("key"), job.key())
    return _state_problem(state, job.game, job.input_size, job.frame_stack)


def run_pretraining(job: PretrainJob) -> Path:
    """The pre-trained checkpoint for ``job``: ``settings.checkpoint`` (a file, or a
    published network's short name) when given, else the cached one of the same
    configuration, else a new pre-training stored in the cache.

    A cache file that does not pass :func:`checkpoint_problem` (torn, another
    configuration's or game's, other shapes) is pre-trained again with a warning naming
    it; a broken ``settings.checkpoint`` raises :class:`CheckpointError`, since it is
    the user's file.
    """
    given = job.settings.checkpoint
    if given:
        path = published.resolve(given)
        if not path.is_file():
            problem = published.missing_message(given)
            raise CheckpointError(f"pretrain.checkpoint={given}: {problem}")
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
            # save_with_digest below replaces it atomically: it stays until a good one exists
            warnings.warn(
                f"pre-training cache {cached} {problem}; pre-training again", stacklevel=3
            )
        final = read_verified(pretrain(job))
        # the cache keeps what transfer needs, not the optimizer, RNG and logger of this run
        for key in ("optimizer", "rng", "logger"):
            final.pop(key)
        save_with_digest(final, cached)
    log.info("pre-trained checkpoint cached at %s", cached)
    return cached
