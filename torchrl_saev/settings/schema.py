"""The schema of the commands' configuration: the library's typed settings as Hydra
structured configs, registered in Hydra's ``ConfigStore`` (as TorchRL registers its own,
``torchrl/trainers/algorithms/configs``), so that a wrong type or an unknown key, in a
YAML file of ``conf/`` or on the command line, fails when Hydra composes the config and
names its full key.

``conf/config.yaml`` starts from :class:`RunSettings` (``_schema``); each file of the
``algo``, ``pretrain`` and ``transfer`` groups starts from its group's schema (their
``_schema*`` entries), since the root cannot know which option a group holds. The YAML
files keep the paper's values; the dataclasses' defaults are the library's, for a user
who builds them directly. The commands turn the composed config into these objects once
(:func:`torchrl_saev.settings.typed.typed_settings`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from torchrl_saev.pretraining.config import PretrainSettings
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.training.config import (
    CollectorConfig,
    EnvConfig,
    EvalConfig,
    HeadStartConfig,
    LoggerConfig,
    LossConfig,
    OptimConfig,
    SILConfig,
)


@dataclass(frozen=True)
class LossSettings(LossConfig):
    """``loss.*``: the A3C loss's coefficients and the return space's ``gamma`` and the
    authors' ``reward_shift`` (0: off)."""

    gamma: float = 0.99
    reward_shift: float = 0.0


@dataclass(frozen=True)
class SILSwitch:
    """``algo.sil`` of an algo without the self-imitation learner (a3c, a3ctb): only
    ``enabled``, so that their composed config holds none of SIL's keys."""

    enabled: bool = False

    def as_config(self) -> SILConfig:
        return SILConfig(enabled=self.enabled)


@dataclass(frozen=True)
class AlgoSettings:
    """``algo=a3c`` or ``a3ctb``: the A3C variant (clipped rewards or h-transformed
    returns) without SIL."""

    name: str = MISSING
    label: str = MISSING
    # as ReturnSpace.of_settings reads a stored config that lacks them
    transformed: bool = False
    clip_rewards: bool = False
    sil: SILSwitch = field(default_factory=SILSwitch)


@dataclass(frozen=True)
class SILAlgoSettings:
    """``algo=a3c_sil`` or ``a3ctb_sil``: the A3C variant and its self-imitation learner."""

    name: str = MISSING
    label: str = MISSING
    transformed: bool = False
    clip_rewards: bool = False
    sil: SILConfig = field(default_factory=lambda: SILConfig(enabled=True))


@dataclass(frozen=True)
class TransferSettings(HeadStartConfig):
    """``transfer.*``: which layers are copied (``mode`` all or no_fc), fc2's rescaling
    (``normalize_fc2`` auto, true or false) and the options beyond the paper."""

    name: str = MISSING
    mode: str = "all"
    # auto or a bool: OmegaConf 2.3 has no union of str and bool (checks.py names a bad one)
    normalize_fc2: Any = "auto"


@dataclass(frozen=True)
class CheckpointSettings:
    """``checkpoint.*``: whether each checkpoint keeps the SIL memory."""

    keep_memory: bool = True


@dataclass(frozen=True)
class DemoSettings:
    """``demos.*``: where the human demonstrations come from and which episodes."""

    source: str | None = None
    root: str | None = None
    download: bool = True
    verify: bool = True
    episodes: list[int] | None = None


@dataclass(frozen=True)
class RunSettings:
    """The whole composed config of ``torchrl_saev.train`` and ``torchrl_saev.pretrain``
    (``conf/config.yaml``), in its keys' order."""

    algo: Any = MISSING
    pretrain: Any = MISSING
    transfer: Any = MISSING
    game: str = MISSING
    seed: int = 0
    total_steps: int = MISSING
    device: str = "cpu"
    resume: str | None = None
    run_dir: str = MISSING
    env: EnvConfig = field(default_factory=EnvConfig)
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    loss: LossSettings = field(default_factory=LossSettings)
    optim: OptimConfig = field(default_factory=OptimConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    checkpoint: CheckpointSettings = field(default_factory=CheckpointSettings)
    demos: DemoSettings = field(default_factory=DemoSettings)

    def return_space(self) -> ReturnSpace:
        """The learners' return space: ``loss.gamma``, ``algo.transformed``,
        ``algo.clip_rewards`` and ``loss.reward_shift``."""
        return ReturnSpace(
            gamma=self.loss.gamma,
            transformed=self.algo.transformed,
            clip_rewards=self.algo.clip_rewards,
            reward_shift=self.loss.reward_shift,
        )


#: (group, name, schema): the schemas the files of ``conf/`` start from
SCHEMAS: tuple[tuple[str | None, str, type], ...] = (
    (None, "_schema", RunSettings),
    ("algo", "_schema", AlgoSettings),
    ("algo", "_schema_sil", SILAlgoSettings),
    ("pretrain", "_schema", PretrainSettings),
    ("transfer", "_schema", TransferSettings),
)


def writable(schema: type) -> DictConfig:
    """``schema`` as a structured config that YAML values can be merged into: the
    settings are frozen dataclasses, which OmegaConf turns into read-only nodes."""
    node = OmegaConf.structured(schema)
    _clear_readonly(node)
    return node


def _clear_readonly(node: DictConfig) -> None:
    OmegaConf.set_readonly(node, False)
    for key in node:
        child = node._get_node(key)
        if isinstance(child, DictConfig):
            _clear_readonly(child)


def register_schemas() -> None:
    """Stores :data:`SCHEMAS` in Hydra's ``ConfigStore``; done once, on import of
    :mod:`torchrl_saev.settings.packaged_conf`, before any command composes."""
    store = ConfigStore.instance()
    for group, name, schema in SCHEMAS:
        store.store(group=group, name=name, node=writable(schema))
