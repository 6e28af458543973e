"""The network of any checkpoint the library writes, with the game and frames it plays.

A training checkpoint (``<run>/checkpoints/last.pt``), a pre-training one
(``<run>/pretrain/last.pt``, a cached entry of ``$TORCHRL_SAEV_CACHE/pretrain``, or a
published network, by file or short name, e.g. ``MsPacman_sl_v_ae_s0``) or a run
directory (its training checkpoint, else its pre-training one) give the same thing: the
paper's network with the checkpoint's weights, and the env settings it was trained
with, so that ``play`` and ``inspect`` show the policy as it was trained. A file that
carries the digest of its content is checked against it
(:mod:`~torchrl_saev.artefacts.checkpoint_digest`), wherever it sits.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torchrl_saev.pretraining.published as published
from torchrl_saev.artefacts.checkpoint import CheckpointError
from torchrl_saev.artefacts.checkpoint_digest import read_verified
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.envs.atari import AtariFrames
from torchrl_saev.envs.games import resolve_game
from torchrl_saev.models import A3CNetwork
from torchrl_saev.reporting.runs import format_steps
from torchrl_saev.training.atari_parts import AtariEnvMaker
from torchrl_saev.training.config import EnvConfig


@dataclass
class CheckpointNetwork:
    """``network`` (eval mode) of the checkpoint at ``path``, trained on ``game`` with
    frames made as ``env`` says; ``label`` names it in a figure or a log line."""

    path: Path
    network: A3CNetwork
    game: str
    env: EnvConfig
    label: str

    def testing_env(self) -> AtariFrames:
        """The testing env of ``game`` with the frames the network was trained on (raw
        game scores)."""
        return AtariEnvMaker(self.game, self.env).gym_env()


def checkpoint_file(path: str | os.PathLike) -> Path:
    """``path`` itself, the published network of that short name
    (:mod:`~torchrl_saev.pretraining.published`), or the checkpoint of the run directory
    ``path``; a published network whose sha256 is not its manifest's is refused."""
    given, path = path, published.resolve(path)
    if not path.is_dir():
        if not path.is_file():
            raise CheckpointError(f"{given}: no run directory, {published.missing_message(given)}")
        problem = published.digest_problem(path)
        if problem is not None:
            raise CheckpointError(f"{path} {problem}")
        return path
    run = RunDir(path)
    for candidate in (run.checkpoint, run.pretrain_checkpoint):
        if candidate.is_file():
            return candidate
    raise CheckpointError(
        f"{path}: the run directory has no checkpoint (expected "
        f"{run.checkpoint.relative_to(path)} or {run.pretrain_checkpoint.relative_to(path)})"
    )


def _label(checkpoint: Mapping[str, Any]) -> str:
    if "pretrain" in checkpoint:
        info = checkpoint["pretrain"]
        name = info.get("label", info.get("name", "pre-trained"))
        return f"{name} {checkpoint.get('update', info.get('updates', '?'))} updates"
    algo = checkpoint.get("config", {}).get("algo", {})
    step = checkpoint.get("step")
    steps = "?" if step is None else format_steps(step)
    return f"{algo.get('label', algo.get('name', 'trained'))} step {steps}"


def _env(checkpoint: Mapping[str, Any]) -> EnvConfig:
    stored = dict(checkpoint.get("config", {}).get("env") or {})
    for key in ("input_size", "frame_stack"):  # a pre-training checkpoint records its own
        if key in checkpoint:
            stored[key] = checkpoint[key]
    known = EnvConfig.__dataclass_fields__
    return EnvConfig(**{k: v for k, v in stored.items() if k in known})


def load_checkpoint_network(path: str | os.PathLike) -> CheckpointNetwork:
    """The network of the checkpoint (or run directory) at ``path``.

    Raises:
        CheckpointError: no checkpoint there, an unreadable file, content that is not
            the one its digest records, or weights that do not fit the paper's network;
            the message names the file.
    """
    file = checkpoint_file(path)
    # checkpoint_file checked the sha256 of a file its manifest lists
    checkpoint = read_verified(file, vouched=published.listing(file) is not None)
    state = checkpoint.get("network")
    if not isinstance(state, Mapping) or "fc2.weight" not in state:
        raise CheckpointError(
            f"{file}: not a torchrl_saev checkpoint (no network with a policy head 'fc2'; "
            f"keys: {sorted(checkpoint)})"
        )
    game = checkpoint.get("game") or checkpoint.get("config", {}).get("game")
    if game is None:
        raise CheckpointError(f"{file}: the checkpoint does not record its game")
    env = _env(checkpoint)
    network = A3CNetwork(state["fc2.weight"].shape[0], env.input_size, env.frame_stack)
    try:
        network.load_state_dict(state)
    except RuntimeError as err:
        first = str(err).strip().splitlines()
        raise CheckpointError(
            f"{file}: its weights do not fit the paper's network for input "
            f"{(env.frame_stack, env.input_size, env.input_size)}: {' '.join(first[:3])}"
        ) from None
    return CheckpointNetwork(file, network.eval(), resolve_game(game), env, _label(checkpoint))
