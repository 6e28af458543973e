"""The training loop's typed settings; the defaults are the paper's (Table 2).

Each dataclass is the schema of one group of ``conf/config.yaml``
(:mod:`torchrl_saev.settings.schema`), and ``torchrl_saev.train`` gets them from
:func:`~torchrl_saev.settings.typed.typed_settings`; a library user builds them
directly, e.g. ``TrainerConfig(run_dir="runs/x", total_steps=60_000)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

from torchrl_saev.artefacts.game_video import video_problem
from torchrl_saev.loggers import LoggerSettings
from torchrl_saev.models.precision import PRECISIONS
from torchrl_saev.training.collector import actors_per_worker

#: ``optim.kind``: tf or torch (:data:`torchrl_saev.training.optim.OPTIMIZERS`)
OPTIMIZER_KINDS = ("tf", "torch")
#: ``algo.sil.mode``: a thread beside the A3C learner (the paper) or deterministic rounds
SIL_MODES = ("async", "interleaved")


def value_problem(
    key: str, value: Any, ok: Callable[[float], bool], allowed: str, *, integer: bool = True
) -> str | None:
    """Why ``value`` of the dotted ``key`` is not a number (an int if ``integer``) that
    satisfies ``ok``, as ``"<key>=<value>: <allowed>"``; None when it is."""
    kinds = int if integer else (int, float)
    # bool is an int in Python, but total_steps=true is a mistake
    if isinstance(value, bool) or not isinstance(value, kinds) or not ok(value):
        return f"{key}={shown(value)}: {allowed}"
    return None


def positive_problem(key: str, value: Any, what: str) -> str | None:
    return value_problem(key, value, lambda v: v > 0, f"must be a positive integer ({what})")


def choice_problem(key: str, value: Any, choices: Sequence[Any]) -> str | None:
    if value in choices:
        return None
    return f"{key}={value}: expected {' or '.join(str(c) for c in choices)}"


def shown(value: Any) -> Any:
    """``value`` as the user typed it: the schema makes ``optim.lr=0`` the float 0.0."""
    return int(value) if isinstance(value, float) and value.is_integer() else value


def found(*problems: str | None) -> list[str]:
    return [p for p in problems if p]


@dataclass(frozen=True)
class EnvConfig:
    """``env.*``: the Atari preprocessing."""

    input_size: int = 88
    frame_stack: int = 4
    noop_max: int = 30
    episodic_life: bool = True


@dataclass(frozen=True)
class CollectorConfig:
    """``collector.*``: A3C's ``num_actors`` actor-learners packed into ``num_workers``
    processes, segments of ``t_max`` steps, the actors' policy ``device``."""

    num_actors: int = 16
    num_workers: int = 1
    t_max: int = 20
    device: str = "cpu"

    def problems(self, prefix: str = "collector.") -> list[str]:
        """Why the actors cannot run so, one ``<prefix><key>=<value>: ...`` line each."""
        actors = positive_problem(f"{prefix}num_actors", self.num_actors, "A3C's actor-learners")
        workers = positive_problem(f"{prefix}num_workers", self.num_workers, "processes of actors")
        problems = found(
            positive_problem(f"{prefix}t_max", self.t_max, "steps per actor segment"),
            actors,
            workers,
        )
        if actors is None and workers is None:
            try:
                actors_per_worker(self.num_actors, self.num_workers)
            except ValueError as err:
                problems.append(str(err))
        return problems


@dataclass(frozen=True)
class EvalConfig:
    """``eval.*``: a testing score of ``steps`` agent steps every ``interval`` steps;
    with ``video`` its first game is recorded into the run's ``videos/``."""

    interval: int = 1_000_000
    steps: int = 125_000
    at_start: bool = True
    num_envs: int = 1
    background: bool = True
    video: bool = False

    def problems(self, prefix: str = "eval.") -> list[str]:
        """Why testing cannot run so, one ``<prefix><key>=<value>: ...`` line each."""
        return found(
            # 0 would make the next testing step never move past the current one
            positive_problem(
                f"{prefix}interval", self.interval, "agent steps between testing scores"
            ),
            positive_problem(f"{prefix}steps", self.steps, "agent steps of play per testing score"),
            positive_problem(
                f"{prefix}num_envs", self.num_envs, "testing games played side by side"
            ),
            self.video_problem(prefix),
        )

    def video_problem(self, prefix: str = "eval.") -> str | None:
        """Why ``video=true`` cannot record here, if it is set."""
        if not self.video:
            return None
        if self.num_envs != 1:
            return (
                f"{prefix}video=true: records the one-env testing player, "
                f"got {prefix}num_envs={self.num_envs} (set {prefix}num_envs=1)"
            )
        missing = video_problem()
        return f"{prefix}video=true: {missing}" if missing else None


@dataclass(frozen=True)
class LoggerConfig(LoggerSettings):
    """``logger.*`` of training: the TorchRL logger of
    :class:`~torchrl_saev.loggers.LoggerSettings` (csv, tensorboard, wandb or mlflow;
    ``dir`` None: ``<run_dir>/logs``) and the agent steps between training log lines."""

    log_interval: int = 10_000

    def logger_settings(self) -> LoggerSettings:
        """The logger's own settings, without the training loop's ``log_interval``."""
        return LoggerSettings(**{f.name: getattr(self, f.name) for f in fields(LoggerSettings)})


@dataclass(frozen=True)
class OptimConfig:
    """``optim.*``: the shared RMSProp (``kind`` tf or torch), its clipping and the
    learning rate's linear annealing to 0 over ``anneal_steps`` agent steps (``None``:
    over the run's ``total_steps``, as the authors' code anneals over its run length)."""

    kind: str = "tf"
    lr: float = 7.0e-4
    alpha: float = 0.99
    eps: float = 1.0e-5
    momentum: float = 0.0
    max_grad_norm: float | None = 0.5
    anneal_lr: bool = True
    anneal_steps: int | None = None
    compile_step: bool = True

    def problems(self, prefix: str = "optim.") -> list[str]:
        """Why this optimizer cannot be made, one ``<prefix><key>=<value>: ...`` line each."""
        return found(
            choice_problem(f"{prefix}kind", self.kind, OPTIMIZER_KINDS),
            value_problem(f"{prefix}lr", self.lr, lambda v: v > 0, "must be > 0", integer=False),
            value_problem(f"{prefix}eps", self.eps, lambda v: v > 0, "must be > 0", integer=False),
            value_problem(
                f"{prefix}alpha",
                self.alpha,
                lambda v: 0 <= v < 1,
                "must be in [0, 1)",
                integer=False,
            ),
            value_problem(
                f"{prefix}momentum", self.momentum, lambda v: v >= 0, "must be >= 0", integer=False
            ),
            None
            if self.anneal_steps is None
            else positive_problem(
                f"{prefix}anneal_steps", self.anneal_steps, "agent steps to anneal lr over, or null"
            ),
        )


@dataclass(frozen=True)
class LossConfig:
    """The A3C loss's coefficients (``loss.*``; gamma belongs to the return space) and
    whether its targets' recursion is compiled."""

    entropy_coeff: float = 0.01
    critic_coeff: float = 0.5
    compile_targets: bool = True


@dataclass(frozen=True)
class SILConfig:
    """``algo.sil.*``: the self-imitation learner and its replay memory D."""

    enabled: bool = False
    capacity: int = 1_000_000
    batch_size: int = 512
    minibatches: int = 4
    min_size: int = 2048
    value_coeff: float = 0.5
    min_count: int = 1
    advantage_clip: float | None = None
    max_nlogp: float | None = None
    entropy_coeff: float = 0.0
    prioritized: bool = False
    alpha: float = 0.6
    beta: float = 0.4
    mode: str = "async"
    rounds_per_update: float = 0.05
    max_sample_ratio: float | None = None
    load_demos: bool = False

    def problems(self, prefix: str = "algo.sil.") -> list[str]:
        """Why this self-imitation learner cannot run, one line each."""
        return found(
            choice_problem(f"{prefix}mode", self.mode, SIL_MODES) if self.enabled else None
        )


@dataclass(frozen=True)
class ProbeConfig:
    """``transfer.probe.*``: the head-start measurements (``head_start.csv``) every
    ``interval`` agent steps (``None``: off) on ``states`` demonstration states; with
    ``updates`` false, the policy's measurements and RMSProp's step sizes only, without
    the per-learner update norms (which copy the parameters at every step)."""

    interval: int | None = None
    states: int = 512
    updates: bool = True


@dataclass(frozen=True)
class HeadStartConfig:
    """``transfer.*`` beyond the paper, all off by default: the options that keep a
    transferred policy and the ablations that measure what erases it (``transfer.probe``).

    - ``critic_warmup``: for the first N agent steps only the value head learns (A3C's
      and SIL's gradients to the trunk and the policy head are dropped);
    - ``kl_coeff``: a KL penalty towards the transferred policy on the A3C updates,
      annealed linearly to 0 over ``kl_decay_steps`` agent steps (``None``: constant),
      or, with ``kl_target``, adapted to hold that KL (PPO's adaptive rule);
    - ``lr_scale``: the learning rate times this for the first ``lr_scale_steps`` steps;
    - ``hold_square_avg_steps``: RMSProp's decay is 1 for the first N steps, so its
      mean square stays at its start value 1 (plain SGD at lr: an ablation);
    - ``square_avg_floor_steps``: for the first N steps RMSProp's step divides by
      ``sqrt(max(ms, eps ** (t / N)) + eps)``: its size grows geometrically from lr to
      its ceiling ``lr / sqrt(2 eps)`` over N steps rather than within the first ~20k,
      while the mean square decays as without it (``optim.kind=tf`` only);
    - ``demo_coeff``: the demonstrators' actions' negative log-likelihood on the
      demonstration transitions of SIL's minibatches, annealed linearly to 0 over
      ``demo_decay_steps`` agent steps (``None``: constant); needs the demonstrations
      in D (``algo.sil.load_demos``).
    """

    critic_warmup: int = 0
    kl_coeff: float = 0.0
    kl_decay_steps: int | None = None
    kl_target: float | None = None
    lr_scale: float = 1.0
    lr_scale_steps: int = 0
    hold_square_avg_steps: int = 0
    square_avg_floor_steps: int = 0
    demo_coeff: float = 0.0
    demo_decay_steps: int | None = None
    probe: ProbeConfig = field(default_factory=ProbeConfig)

    def problems(self, prefix: str = "transfer.") -> list[str]:
        """Why these options cannot run as set, one line each; what they need of the
        other groups (the optimizer's kind, SIL's memory) is
        :meth:`~torchrl_saev.settings.schema.RunSettings.problems`."""
        floor = self.square_avg_floor_steps
        what = "agent steps of the floor under RMSProp's mean square"
        return found(
            positive_problem(f"{prefix}square_avg_floor_steps", floor, what) if floor else None,
            None
            if self.demo_coeff == 0
            else value_problem(
                f"{prefix}demo_coeff",
                self.demo_coeff,
                lambda v: v > 0,
                "must be >= 0",
                integer=False,
            ),
            self._kl_target_problem(prefix),
        )

    def _kl_target_problem(self, prefix: str) -> str | None:
        """``kl_target`` adapts a KL penalty that starts at ``kl_coeff`` instead of
        scheduling it."""
        key, target = f"{prefix}kl_target", self.kl_target
        if target is None:
            return None
        problem = value_problem(
            key, target, lambda v: v > 0, "must be > 0 (or null)", integer=False
        )
        if problem:
            return problem
        if not self.kl_coeff:
            return f"{key}={target}: adapts the KL penalty; set {prefix}kl_coeff > 0, its start"
        if self.kl_decay_steps is not None:
            return (
                f"{key}={target}: adapts the coefficient that {prefix}kl_decay_steps="
                f"{self.kl_decay_steps} would anneal; set one of them"
            )
        return None


@dataclass(frozen=True)
class TrainerConfig:
    """What :class:`~torchrl_saev.training.trainer.Trainer` reads.

    ``config`` is the run's whole configuration as plain data: it is written to
    ``config.yaml`` and into every checkpoint, and a resume compares it.
    """

    run_dir: str
    total_steps: int = 50_000_000
    seed: int = 0
    device: str = "cpu"
    precision: str = "fp32"
    name: str = "train"
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    keep_memory: bool = True
    config: dict[str, Any] = field(default_factory=dict)

    def problems(self) -> list[str]:
        """Why the loop cannot run with these settings, one line per key; for callers
        that build it without the commands' checks."""
        return found(
            positive_problem("total_steps", self.total_steps, "agent steps to train"),
            choice_problem("precision", self.precision, PRECISIONS),
            *self.eval.problems(),
            *self.collector.problems(),
        )
