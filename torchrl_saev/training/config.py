"""The training loop's typed settings; the defaults are the paper's (Table 2).

Each dataclass mirrors one group of ``conf/config.yaml`` (``torchrl_saev.train`` builds
them with :func:`~torchrl_saev.settings.typed.from_mapping`); a library user builds them
directly, e.g. ``TrainerConfig(run_dir="runs/x", total_steps=60_000)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from torchrl_saev.loggers import LoggerSettings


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


@dataclass(frozen=True)
class LoggerConfig(LoggerSettings):
    """``logger.*`` of training: the TorchRL logger of
    :class:`~torchrl_saev.loggers.LoggerSettings` (csv, tensorboard, wandb or mlflow;
    ``dir`` None: ``<run_dir>/logs``) and the agent steps between training log lines."""

    log_interval: int = 10_000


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


@dataclass(frozen=True)
class ProbeConfig:
    """``transfer.probe.*``: the head-start measurements (``head_start.csv``) every
    ``interval`` agent steps (``None``: off) on ``states`` demonstration states."""

    interval: int | None = None
    states: int = 512


@dataclass(frozen=True)
class HeadStartConfig:
    """``transfer.*`` beyond the paper, all off by default: the options that keep a
    transferred policy and the ablations that measure what erases it (issue 18).

    - ``critic_warmup``: for the first N agent steps only the value head learns (A3C's
      and SIL's gradients to the trunk and the policy head are dropped);
    - ``kl_coeff``: a KL penalty towards the transferred policy on the A3C updates,
      annealed linearly to 0 over ``kl_decay_steps`` agent steps (``None``: constant);
    - ``lr_scale``: the learning rate times this for the first ``lr_scale_steps`` steps;
    - ``hold_square_avg_steps``: RMSProp's decay is 1 for the first N steps, so its
      mean square stays at its start value 1 (plain SGD at lr: an ablation).
    """

    critic_warmup: int = 0
    kl_coeff: float = 0.0
    kl_decay_steps: int | None = None
    lr_scale: float = 1.0
    lr_scale_steps: int = 0
    hold_square_avg_steps: int = 0
    probe: ProbeConfig = field(default_factory=ProbeConfig)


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
    name: str = "train"
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    keep_memory: bool = True
    config: dict[str, Any] = field(default_factory=dict)
