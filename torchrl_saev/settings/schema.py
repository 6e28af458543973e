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

from dataclasses import dataclass, field, fields
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from torchrl_saev.data.selection import demo_episodes
from torchrl_saev.envs.games import UnknownGameError, resolve_game
from torchrl_saev.models.precision import PRECISIONS
from torchrl_saev.pretraining.config import PretrainSettings
from torchrl_saev.pretraining.transfer import NORMALIZE_FC2, TRANSFER_LAYERS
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
    choice_problem,
    found,
    positive_problem,
    shown,
)

#: the ``pretrain`` options that pre-train (``none`` does not)
PRETRAIN_OPTIONS = ("sl", "sl_v", "sl_v_ae", "ae")


@dataclass(frozen=True)
class LossSettings(LossConfig):
    """``loss.*``: the A3C loss's coefficients and the return space's ``gamma`` and the
    authors' ``reward_shift`` (0: off)."""

    gamma: float = 0.99
    reward_shift: float = 0.0


@dataclass(frozen=True)
class AlgoSettings:
    """``algo=a3c`` or ``a3ctb``: the A3C variant (clipped rewards or h-transformed
    returns) without SIL."""

    name: str = MISSING
    label: str = MISSING
    # as ReturnSpace.of_settings reads a stored config that lacks them
    transformed: bool = False
    clip_rewards: bool = False
    # only ``enabled`` is read (SIL off); untyped so that a3c/a3ctb's composed config holds
    # none of SIL's keys, and an experiment that sets one (``+exp=mspacman``'s load_demos)
    # still composes with them (``+sweep=fig1_baselines``)
    sil: dict[str, Any] = field(default_factory=lambda: {"enabled": False})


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
    # auto or a bool: OmegaConf 2.3 has no union of str and bool (problems names a bad one)
    normalize_fc2: Any = "auto"

    def problems(self, prefix: str = "transfer.") -> list[str]:
        """Why this transfer cannot be made, one line each, with the head-start options'."""
        return found(
            choice_problem(f"{prefix}mode", self.mode, tuple(TRANSFER_LAYERS)),
            None
            if self.normalize_fc2 in NORMALIZE_FC2
            else f"{prefix}normalize_fc2={self.normalize_fc2}: expected auto, true or false",
            *super().problems(prefix),
        )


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
    precision: str = "fp32"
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

    @property
    def sil(self) -> SILConfig:
        """``algo.sil`` as the learner's settings (an algo without SIL: its ``enabled``
        and any SIL key it sets, the others SILConfig's defaults)."""
        sil = self.algo.sil
        if isinstance(sil, SILConfig):
            return sil
        return SILConfig(**{f.name: sil[f.name] for f in fields(SILConfig) if f.name in sil})

    @property
    def pretraining(self) -> bool:
        return self.pretrain.name != "none"

    def problems(self) -> list[str]:
        """Why a training run cannot work with these settings, one ``<key>=<value>: ...``
        line each, all found at once; each group checks its own keys, this what needs
        two of them. What needs the machine (devices, files) is
        :func:`torchrl_saev.settings.checks.check_settings`."""
        problems = found(
            positive_problem("total_steps", self.total_steps, "agent steps to train"),
            *self.eval.problems(),
            *self.collector.problems(),
            *self.sil.problems(),
            *self.optim.problems(),
            *self.transfer.problems(),
            self._floor_problem(),
            self._demo_coeff_problem(),
        )
        if self.pretraining:
            problems += self.pretrain_problems()
        reads_demos = self.pretraining or (self.sil.enabled and self.sil.load_demos)
        return problems + self.input_problems(demos=reads_demos)

    def input_problems(self, demos: bool) -> list[str]:
        """What both commands check alike: ``game``, ``precision`` and, where the run reads
        them (``demos``), the demonstrations of ``demos.episodes``."""
        game = self.game_problem()
        return found(
            game,
            choice_problem("precision", self.precision, PRECISIONS),
            self.demos_problem() if demos and game is None else None,
        )

    def pretrain_problems(self) -> list[str]:
        """The ``pretrain.*`` keys of a pre-training (``pretrain`` other than ``none``)."""
        if not self.pretraining:
            return [f"pretrain=none: choose a pre-training ({', '.join(PRETRAIN_OPTIONS)})"]
        return self.pretrain.problems()

    def game_problem(self) -> str | None:
        try:
            resolve_game(self.game)
        except UnknownGameError as err:
            return f"game={self.game}: {err}"
        return None

    def demos_problem(self) -> str | None:
        try:
            demo_episodes(self.game, self.demos.episodes)
        except ValueError as err:
            return f"demos.episodes={self.demos.episodes}: {err}"
        return None

    def _floor_problem(self) -> str | None:
        steps = self.transfer.square_avg_floor_steps
        if steps and isinstance(steps, int) and steps > 0 and self.optim.kind != "tf":
            return (
                f"transfer.square_avg_floor_steps={steps}: floors RMSpropTF's mean square; "
                "needs optim.kind=tf"
            )
        return None

    def _demo_coeff_problem(self) -> str | None:
        """``transfer.demo_coeff`` learns from the demonstrations in SIL's memory D."""
        coeff = self.transfer.demo_coeff
        if coeff > 0 and not (self.sil.enabled and self.sil.load_demos):
            return (
                f"transfer.demo_coeff={shown(coeff)}: learns from the demonstrations in SIL's "
                "memory; needs an algo with SIL and algo.sil.load_demos=true"
            )
        return None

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
