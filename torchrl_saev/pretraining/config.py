"""What one pre-training is: its settings (``conf/pretrain/*.yaml``), demonstrations and
return space. ``python -m torchrl_saev.pretrain`` and ``torchrl_saev.train`` build a
:class:`PretrainJob` from Hydra's config; a library user builds one directly."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.loggers import LoggerSettings
from torchrl_saev.objectives.saev import REDUCTIONS, VALUE_LOSSES
from torchrl_saev.return_space import ReturnSpace

#: Settings that do not change the trained weights, left out of the cache key.
NOT_HASHED = (
    "checkpoint",
    "cache_dir",
    "label",
    "log_interval",
    "eval_interval",
    "checkpoint_interval",
)


def key_digest(key: Mapping[str, Any]) -> str:
    """The 16 hex digits that name a pre-training's :meth:`PretrainJob.key` in its cache
    file (``<game>_<name>_<digest>.pt``)."""
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class PretrainSettings:
    """``pretrain.*``: the loss terms and weights, Adam and the update budget (Table 2)."""

    name: str
    label: str | None = None
    supervised: bool = True
    value: bool = True
    reconstruction: bool = True
    supervised_weight: float = 1.0
    value_weight: float = 1.0
    reconstruction_weight: float = 1.0
    reconstruction_reduction: str = "mean"
    value_loss: str = "squared"
    l2: float = 1.0e-5
    lr: float = 5.0e-4
    eps: float = 1.0e-5
    betas: tuple[float, float] = (0.9, 0.999)
    updates: int = 50_000
    batch_size: int = 32
    holdout_episodes: tuple[int, ...] = ()
    eval_interval: int = 1_000
    log_interval: int = 100
    checkpoint_interval: int = 5_000
    checkpoint: str | None = None
    cache_dir: str | None = None

    def __post_init__(self) -> None:
        # as tuples whether built directly or from a config's lists (OmegaConf.to_object)
        object.__setattr__(self, "betas", tuple(self.betas))
        object.__setattr__(self, "holdout_episodes", tuple(self.holdout_episodes))

    def problems(self) -> list[str]:
        """Why these settings cannot pre-train, one ``pretrain.<key>=<value>: ...`` line
        each (:func:`settings_problems`); :class:`PretrainJob` refuses them."""
        return settings_problems(asdict(self))

    def hashed(self) -> dict[str, Any]:
        """The settings that decide the weights: the cache key's ``"pretrain"`` entry."""
        settings = {k: v for k, v in asdict(self).items() if k not in NOT_HASHED}
        # only the autoencoder term reads it, so [SL]/[SL+V] caches from before it existed
        # stay valid
        if not self.reconstruction:
            settings.pop("reconstruction_reduction")
        # hashed only when not the paper's, so the caches from before it existed stay valid
        if not self.value or self.value_loss == "squared":
            settings.pop("value_loss")
        return settings


def settings_problems(settings: Mapping[str, Any]) -> list[str]:
    """Why the ``pretrain.*`` values in ``settings`` cannot pre-train, one line each."""
    problems = []
    if not (settings.get("supervised") or settings.get("value") or settings.get("reconstruction")):
        problems.append(
            f"pretrain={settings.get('name')}: pretrain.supervised, pretrain.value and "
            "pretrain.reconstruction are all false; at least one loss term must be on"
        )
    for key, what in (("updates", "minibatch updates"), ("batch_size", "states per minibatch")):
        value = settings.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
            problems.append(f"pretrain.{key}={value}: must be a positive integer ({what})")
    reduction = settings.get("reconstruction_reduction", "mean")
    if reduction not in REDUCTIONS:
        problems.append(
            f"pretrain.reconstruction_reduction={reduction}: expected {' or '.join(REDUCTIONS)}"
        )
    value_loss = settings.get("value_loss", "squared")
    if value_loss not in VALUE_LOSSES:
        problems.append(f"pretrain.value_loss={value_loss}: expected {' or '.join(VALUE_LOSSES)}")
    return problems


@dataclass(frozen=True)
class DemoSource:
    """The demonstrations: ``game`` (as :func:`~torchrl_saev.envs.resolve_game` names
    it), the episode ids, where they are kept, whether to download them and to check them
    against the pinned manifest (not part of :meth:`PretrainJob.key`: it changes no weights).
    ``source`` is ``demos.source``: None for the public files, ``"minari:<dataset id>"``
    for a Minari dataset (:func:`~torchrl_saev.data.sources.load_demo_source`)."""

    game: str
    episodes: tuple[int, ...]
    root: str | None = None
    download: bool = True
    verify: bool = True
    source: str | None = None


@dataclass(frozen=True)
class PretrainJob:
    """One pre-training: :class:`PretrainSettings` on :class:`DemoSource`, its value head
    learning returns in ``return_space`` (the A3C learner's after transfer).

    ``precision`` is the arithmetic of the loss's forward (``"fp32"``, the paper's, or
    ``"bf16"``: :mod:`torchrl_saev.models.precision`); part of :meth:`key` when not fp32.
    ``run_dir`` holds its resumable ``pretrain/last.pt``; ``logger`` (``logger.*``, its
    ``dir`` by default ``<run_dir>/logs``) is the TorchRL logger of its ``pretrain``
    experiment (a null ``backend``: none); ``config`` is
    the whole configuration as plain data, stored in the checkpoint so that
    ``python -m torchrl_saev.pretrain resume=<run_dir>`` continues it.
    """

    demos: DemoSource
    settings: PretrainSettings
    return_space: ReturnSpace = field(default_factory=ReturnSpace)
    seed: int = 0
    input_size: int = 88
    frame_stack: int = 4
    device: str = "cpu"
    precision: str = "fp32"
    run_dir: str = "."
    logger: LoggerSettings = field(default_factory=LoggerSettings)
    config: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        problems = self.settings.problems()
        if problems:
            raise ValueError("; ".join(problems))

    @property
    def game(self) -> str:
        return self.demos.game

    def key(self) -> dict[str, Any]:
        """Everything that determines the pre-trained weights: the cache key's content,
        also stored in every checkpoint of this pre-training."""
        key = {
            "game": self.game,
            "seed": self.seed,
            "episodes": list(self.demos.episodes),
            "input_size": self.input_size,
            "frame_stack": self.frame_stack,
            "pretrain": self.settings.hashed(),
        }
        if self.settings.value:  # only the value head's target depends on the returns
            key["returns"] = self.return_space.cache_key()
        if self.demos.source is not None:  # absent for the public files: their keys stay
            key["source"] = self.demos.source
        if self.precision != "fp32":  # absent for the paper's, so fp32 keys stay
            key["precision"] = self.precision
        return key

    @property
    def progress_path(self) -> Path:
        """The resumable checkpoint, ``<run_dir>/pretrain/last.pt``."""
        return RunDir(self.run_dir).pretrain_checkpoint

    @property
    def curves_path(self) -> Path:
        """The figure of the logged values, ``<run_dir>/pretrain/curves.png``."""
        return RunDir(self.run_dir).pretrain_curves

    @property
    def log_dir(self) -> Path:
        return RunDir(self.run_dir).logs if self.logger.dir is None else Path(self.logger.dir)
