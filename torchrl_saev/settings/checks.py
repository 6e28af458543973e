"""Every setting that can be checked without doing any work, checked in one place.

``python -m torchrl_saev.train`` calls :func:`check_settings` and
``python -m torchrl_saev.pretrain`` :func:`check_pretrain_settings` before anything
is built, so that a typo fails in a second instead of after pre-training (up to
~80 minutes) and after loading the demonstrations. Each problem names the key, its
value and what is allowed; all problems found are reported at once in one
:class:`SettingsError`. The checks the library's own classes keep for callers that
bypass the config (``actors_per_worker``, :meth:`TrainerConfig.problems
<torchrl_saev.training.config.TrainerConfig.problems>`) are the same functions, not copies.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

import torchrl_saev.pretraining.published as published
from torchrl_saev.artefacts.game_video import video_problem
from torchrl_saev.data.selection import demo_episodes
from torchrl_saev.envs.games import UnknownGameError, resolve_game
from torchrl_saev.loggers import logger_problems
from torchrl_saev.pretraining.cache import given_checkpoint_problem
from torchrl_saev.pretraining.config import settings_problems
from torchrl_saev.pretraining.transfer import NORMALIZE_FC2, TRANSFER_LAYERS
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.settings.errors import SettingsError as SettingsError  # public here too
from torchrl_saev.settings.errors import raise_problems
from torchrl_saev.settings.typed import ConfigError, typed_settings
from torchrl_saev.training.config import loop_problems, number_problem, positive_int_problem
from torchrl_saev.training.optim import OPTIMIZERS
from torchrl_saev.training.sil_learner import SIL_MODES

PRETRAIN_OPTIONS = ("sl", "sl_v", "sl_v_ae", "ae")


def _add(problems: list[str], *found: str | None) -> None:
    problems.extend(p for p in found if p)


def video_setting_problem(cfg: DictConfig) -> str | None:
    """Why ``eval.video=true`` cannot record here, if it is set."""
    if not OmegaConf.select(cfg, "eval.video", default=False):
        return None
    if OmegaConf.select(cfg, "eval.num_envs", default=1) != 1:
        return (
            f"eval.video=true: records the one-env testing player, "
            f"got eval.num_envs={cfg.eval.num_envs} (set eval.num_envs=1)"
        )
    missing = video_problem()
    return f"eval.video=true: {missing}" if missing else None


def square_avg_floor_problem(cfg: DictConfig) -> str | None:
    """Why ``transfer.square_avg_floor_steps`` cannot be used, if it is set."""
    key = "transfer.square_avg_floor_steps"
    steps = OmegaConf.select(cfg, key, default=0)
    if steps == 0:
        return None
    problem = positive_int_problem(cfg, key, "agent steps of the floor under RMSProp's mean square")
    if problem is None and cfg.optim.kind != "tf":
        return f"{key}={steps}: floors RMSpropTF's mean square; needs optim.kind=tf"
    return problem


def demo_coeff_problem(cfg: DictConfig) -> str | None:
    """Why ``transfer.demo_coeff`` cannot be used, if it is set: it learns from the
    demonstrations in SIL's memory D."""
    key = "transfer.demo_coeff"
    coeff = OmegaConf.select(cfg, key, default=0.0)
    if coeff == 0:
        return None
    problem = number_problem(cfg, key, lambda v: v > 0, "must be >= 0", integer=False)
    sil = cfg.algo.sil
    if problem is None and not (sil.enabled and sil.get("load_demos")):
        return (
            f"{key}={coeff}: learns from the demonstrations in SIL's memory; needs "
            "an algo with SIL and algo.sil.load_demos=true"
        )
    return problem


def kl_target_problem(cfg: DictConfig) -> str | None:
    """Why ``transfer.kl_target`` cannot be used, if it is set: it adapts a KL penalty
    that starts at ``transfer.kl_coeff`` instead of scheduling it."""
    key = "transfer.kl_target"
    target = OmegaConf.select(cfg, key, default=None)
    if target is None:
        return None
    problem = number_problem(cfg, key, lambda v: v > 0, "must be > 0 (or null)", integer=False)
    if problem:
        return problem
    if not cfg.transfer.kl_coeff:
        return f"{key}={target}: adapts the KL penalty; set transfer.kl_coeff > 0, its start"
    if cfg.transfer.kl_decay_steps is not None:
        return (
            f"{key}={target}: adapts the coefficient that transfer.kl_decay_steps="
            f"{cfg.transfer.kl_decay_steps} would anneal; set one of them"
        )
    return None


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


def run_dir_of(cfg: DictConfig) -> Path:
    """The directory a command writes into: ``resume`` when it continues a run, else
    ``run_dir``."""
    return Path(cfg.resume) if cfg.get("resume") else Path(cfg.run_dir)


def run_dir_problem(key: str, path: object) -> str | None:
    """Creates the directory ``path`` and writes a file there; why that failed, if it did."""
    try:
        Path(str(path)).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=str(path)):
            pass
    except OSError as err:
        return f"{key}={path}: cannot write a file there ({err.strerror or err})"
    return None


def schema_problems(cfg: DictConfig, *, optional_logger: bool = False) -> list[str]:
    """What :func:`~torchrl_saev.settings.typed.typed_settings` refuses in ``cfg`` (a key
    added with ``+`` that the schema lacks), else why ``logger.*`` cannot log
    (:func:`torchrl_saev.loggers.logger_problems`; ``optional_logger``: null turns the
    logger off)."""
    try:
        settings = typed_settings(cfg)
    except ConfigError as err:
        return [str(err)]
    return logger_problems(settings.logger, optional=optional_logger)


def game_problem(cfg: DictConfig) -> str | None:
    try:
        resolve_game(str(cfg.game))
    except UnknownGameError as err:
        return f"game={cfg.game}: {err}"
    return None


def pretrain_problems(cfg: DictConfig) -> list[str]:
    """The ``pretrain.*`` keys of a pre-training (``pretrain`` other than ``none``)."""
    p = cfg.pretrain
    if p.name == "none":
        return [f"pretrain=none: choose a pre-training ({', '.join(PRETRAIN_OPTIONS)})"]
    problems = settings_problems(OmegaConf.to_container(p, resolve=True))
    if p.get("checkpoint"):
        _add(problems, checkpoint_setting_problem(cfg))
    return problems


def checkpoint_setting_problem(cfg: DictConfig) -> str | None:
    """Why ``pretrain.checkpoint`` (a file or a published network's short name) cannot
    start this run: missing, or :func:`~torchrl_saev.pretraining.cache.given_checkpoint_problem`."""
    given = str(cfg.pretrain.checkpoint)
    path = published.resolve(given)
    if not path.is_file():
        return f"pretrain.checkpoint={given}: {published.missing_message(given)}"
    try:
        game = resolve_game(str(cfg.game))
    except UnknownGameError:
        return None  # reported as game=
    space = ReturnSpace.of_settings(cfg.loss, cfg.algo)
    problem = given_checkpoint_problem(
        path, game, int(cfg.env.input_size), int(cfg.env.frame_stack), space
    )
    return None if problem is None else f"pretrain.checkpoint={path} {problem}"


def _demo_problem(cfg: DictConfig) -> str | None:
    try:
        demo_episodes(cfg.game, cfg.demos.episodes)
    except ValueError as err:
        return f"demos.episodes={cfg.demos.episodes}: {err}"
    return None


def check_settings(cfg: DictConfig) -> None:
    """Checks a training config (``python -m torchrl_saev.train``) before any work.

    Creates ``run_dir`` (it must be writable). Raises :class:`SettingsError`
    listing every problem found.
    """
    problems = loop_problems(cfg)
    _add(problems, positive_int_problem(cfg, "eval.num_envs", "testing games played side by side"))
    _add(problems, video_setting_problem(cfg))
    game = game_problem(cfg)
    _add(problems, game)
    sil = cfg.algo.sil
    if sil.enabled and sil.mode not in SIL_MODES:
        problems.append(f"algo.sil.mode={sil.mode}: expected {' or '.join(SIL_MODES)}")
    if cfg.optim.kind not in OPTIMIZERS:
        problems.append(f"optim.kind={cfg.optim.kind}: expected {' or '.join(OPTIMIZERS)}")
    _add(
        problems,
        number_problem(cfg, "optim.lr", lambda v: v > 0, "must be > 0", integer=False),
        number_problem(cfg, "optim.eps", lambda v: v > 0, "must be > 0", integer=False),
        number_problem(
            cfg, "optim.alpha", lambda v: 0 <= v < 1, "must be in [0, 1)", integer=False
        ),
        number_problem(cfg, "optim.momentum", lambda v: v >= 0, "must be >= 0", integer=False),
    )
    if OmegaConf.select(cfg, "optim.anneal_steps") is not None:
        what = "agent steps to anneal lr over, or null"
        _add(problems, positive_int_problem(cfg, "optim.anneal_steps", what))
    if cfg.transfer.mode not in TRANSFER_LAYERS:
        problems.append(
            f"transfer.mode={cfg.transfer.mode}: expected {' or '.join(TRANSFER_LAYERS)}"
        )
    if cfg.transfer.normalize_fc2 not in NORMALIZE_FC2:
        problems.append(
            f"transfer.normalize_fc2={cfg.transfer.normalize_fc2}: expected auto, true or false"
        )
    _add(problems, square_avg_floor_problem(cfg), demo_coeff_problem(cfg), kl_target_problem(cfg))
    pretraining = cfg.pretrain.name != "none"
    if pretraining:
        problems += pretrain_problems(cfg)
    if game is None and (pretraining or (sil.enabled and sil.load_demos)):
        _add(problems, _demo_problem(cfg))
    _add(
        problems,
        device_problem("device", cfg.device),
        device_problem("collector.device", cfg.collector.device),
        *schema_problems(cfg),
        run_dir_problem("run_dir", cfg.run_dir),
    )
    raise_problems(problems)


def check_pretrain_settings(cfg: DictConfig) -> None:
    """Checks a pre-training config (``python -m torchrl_saev.pretrain``) before any work;
    creates its run directory. Raises :class:`SettingsError` listing every problem."""

    problems = pretrain_problems(cfg)
    game = game_problem(cfg)
    if game is None and cfg.pretrain.name != "none":
        _add(problems, _demo_problem(cfg))
    _add(
        problems,
        game,
        device_problem("device", cfg.device),
        *schema_problems(cfg, optional_logger=True),
        run_dir_problem("resume" if cfg.get("resume") else "run_dir", run_dir_of(cfg)),
    )
    raise_problems(problems)
