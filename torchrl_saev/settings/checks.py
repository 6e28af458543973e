"""The checks of a command's settings before any work: the typed tree's own
(:meth:`RunSettings.problems <torchrl_saev.settings.schema.RunSettings.problems>`, each
group checking its keys) and what needs this machine (the devices, the run directory,
a given pre-trained network's file).

``python -m torchrl_saev.train`` calls :func:`check_settings` and
``python -m torchrl_saev.pretrain`` :func:`check_pretrain_settings` before anything
is built, so that a typo fails in a second instead of after pre-training (up to
~80 minutes) and after loading the demonstrations. Each problem names the key, its
value and what is allowed; all problems found are reported at once in one
:class:`SettingsError`. The library's own classes run the same checks for callers that
bypass the config (:meth:`TrainerConfig.problems
<torchrl_saev.training.config.TrainerConfig.problems>`, :class:`PretrainJob
<torchrl_saev.pretraining.config.PretrainJob>`): the same methods, not copies.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch

import torchrl_saev.pretraining.published as published
from torchrl_saev.envs.games import resolve_game
from torchrl_saev.loggers import logger_problems
from torchrl_saev.models.precision import precision_problem
from torchrl_saev.pretraining.cache import given_checkpoint_problem
from torchrl_saev.settings.errors import SettingsError as SettingsError  # public here too
from torchrl_saev.settings.errors import raise_problems
from torchrl_saev.settings.schema import RunSettings
from torchrl_saev.settings.typed import ConfigError, typed_settings
from torchrl_saev.training.config import found


def device_problem(key: str, value: object) -> str | None:
    """Why ``value`` (``cpu``, ``cuda``, ``cuda:<n>``, ``mps``) cannot be used here, if so."""
    try:
        device = torch.device(str(value))
    except (RuntimeError, ValueError):
        return f"{key}={value}: not a device; use cpu, cuda, cuda:<index> or mps"
    if device.type == "cpu":
        return None
    if device.type == "cuda":
        if not torch.cuda.is_available():
            return (
                f"{key}={value}: no CUDA device is available on this machine "
                f"(torch.cuda.is_available() is False); use {key}=cpu"
            )
        count = torch.cuda.device_count()
        if device.index is not None and device.index >= count:
            return (
                f"{key}={value}: this machine has {count} CUDA device(s), "
                f"cuda:0 to cuda:{count - 1}"
            )
        return None
    if device.type == "mps":
        if not torch.backends.mps.is_available():
            return (
                f"{key}={value}: no MPS device is available on this machine "
                f"(torch.backends.mps.is_available() is False); use {key}=cpu"
            )
        return None
    return f"{key}={value}: device type {device.type!r} is not supported; use cpu, cuda[:n] or mps"


def learner_device_problems(settings: RunSettings) -> tuple[str | None, str | None]:
    """``device``'s problem, and on a usable device, whether it can run ``precision``."""
    device = device_problem("device", settings.device)
    if device is not None:
        return device, None
    return None, precision_problem("precision", settings.precision, settings.device)


def run_dir_of(cfg: Mapping[str, Any]) -> Path:
    """The directory a command writes into: ``resume`` when it continues a run, else
    ``run_dir``."""
    return Path(cfg["resume"]) if cfg.get("resume") else Path(cfg["run_dir"])


def run_dir_problem(key: str, path: object) -> str | None:
    """Creates the directory ``path`` and writes a file there; why that failed, if it did."""
    try:
        Path(str(path)).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=str(path)):
            pass
    except OSError as err:
        return f"{key}={path}: cannot write a file there ({err.strerror or err})"
    return None


def checkpoint_setting_problem(cfg: Mapping[str, Any] | RunSettings) -> str | None:
    """Why ``pretrain.checkpoint`` (a file or a published network's short name) cannot
    start this run: missing, or :func:`~torchrl_saev.pretraining.cache.given_checkpoint_problem`."""
    settings = cfg if isinstance(cfg, RunSettings) else _typed(cfg)
    given = str(settings.pretrain.checkpoint)
    path = published.resolve(given)
    if not path.is_file():
        return f"pretrain.checkpoint={given}: {published.missing_message(given)}"
    if settings.game_problem():
        return None  # reported as game=
    env = settings.env
    problem = given_checkpoint_problem(
        path, resolve_game(settings.game), env.input_size, env.frame_stack, settings.return_space()
    )
    return None if problem is None else f"pretrain.checkpoint={path} {problem}"


def _typed(cfg: Mapping[str, Any]) -> RunSettings:
    try:
        return typed_settings(cfg)
    except ConfigError as err:  # nothing else can be checked without the typed tree
        raise SettingsError([str(err)]) from None


def _given_network_problem(settings: RunSettings) -> str | None:
    if settings.pretraining and settings.pretrain.checkpoint:
        return checkpoint_setting_problem(settings)
    return None


def check_settings(cfg: Mapping[str, Any]) -> RunSettings:
    """Checks a training config (``python -m torchrl_saev.train``) before any work and
    returns its typed tree, the one the command builds from.

    Creates ``run_dir`` (it must be writable). Raises :class:`SettingsError`
    listing every problem found.
    """
    settings = _typed(cfg)
    problems = settings.problems()
    problems += found(
        _given_network_problem(settings),
        *learner_device_problems(settings),
        device_problem("collector.device", settings.collector.device),
        *logger_problems(settings.logger),
        run_dir_problem("run_dir", settings.run_dir),
    )
    raise_problems(problems)
    return settings


def check_pretrain_settings(cfg: Mapping[str, Any]) -> RunSettings:
    """Checks a pre-training config (``python -m torchrl_saev.pretrain``) before any work
    and returns its typed tree; creates its run directory. Raises :class:`SettingsError`
    listing every problem."""
    settings = _typed(cfg)
    problems = settings.pretrain_problems() + settings.input_problems(settings.pretraining)
    problems += found(
        _given_network_problem(settings),
        *learner_device_problems(settings),
        *logger_problems(settings.logger, optional=True),
        run_dir_problem("resume" if settings.resume else "run_dir", run_dir_of(cfg)),
    )
    raise_problems(problems)
    return settings
