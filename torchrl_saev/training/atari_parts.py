"""Builds the trainer's parts for an Atari game from typed settings."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

from torchrl.envs import EnvBase, TransformedEnv

from torchrl_saev.envs import make_vector_atari_env, minimal_action_set
from torchrl_saev.envs.atari import AtariFrames, make_gym_atari_env
from torchrl_saev.envs.reward_shift import RewardShift
from torchrl_saev.models import A3CModules, make_a3c_modules
from torchrl_saev.objectives import DemoSupervisedLoss, SILLoss, TBA3CLoss, TransferKLLoss
from torchrl_saev.replay import SILMemory
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.training.config import (
    EnvConfig,
    EvalConfig,
    HeadStartConfig,
    LossConfig,
    OptimConfig,
    SILConfig,
)
from torchrl_saev.training.episodes import EpisodeQueue
from torchrl_saev.training.head_start_schedule import HeadStartSchedule
from torchrl_saev.training.shared_parameters import SharedParameters
from torchrl_saev.training.sil_learner import SILLearner
from torchrl_saev.training.testing_score import GymTesting, TorchRLTesting
from torchrl_saev.training.trainer import TrainingParts


@dataclass(frozen=True)
class AtariEnvMaker:
    """A picklable ``make_env(num_envs=, seed=)`` for the actors' processes.

    ``return_space`` decides the rewards the env hands out (clipped for plain A3C,
    shifted if set); ``None`` gives raw game points, as the testing env does.
    """

    game: str
    env: EnvConfig = field(default_factory=EnvConfig)
    return_space: ReturnSpace | None = None
    device: str = "cpu"

    def __call__(self, *, num_envs: int, seed: int) -> EnvBase:
        space = self.return_space
        env = make_vector_atari_env(
            self.game,
            num_envs,
            input_size=self.env.input_size,
            frame_stack=self.env.frame_stack,
            episodic_life=self.env.episodic_life,
            noop_max=self.env.noop_max,
            clip_rewards=space is not None and space.clip_rewards,
            seed=seed,
            device=self.device,
        )
        if space is not None and space.reward_shift:
            env = TransformedEnv(env, RewardShift(space.reward_shift))
        return env

    def gym_env(self) -> AtariFrames:
        """One env of the same game as a plain gymnasium env (raw rewards: the testing
        score never reads the learner's reward)."""
        return make_gym_atari_env(
            self.game,
            input_size=self.env.input_size,
            frame_stack=self.env.frame_stack,
            episodic_life=self.env.episodic_life,
            noop_max=self.env.noop_max,
        )


@dataclass(frozen=True)
class AtariSetup:
    """What the Atari parts are built from: the game (a name
    :func:`~torchrl_saev.envs.resolve_game` returns), the learners' return space and
    the settings of the env, the A3C loss, SIL, testing, the optimizer and the options
    of the first steps after a transfer (``head_start``)."""

    game: str
    return_space: ReturnSpace
    env: EnvConfig = field(default_factory=EnvConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    sil: SILConfig = field(default_factory=SILConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    head_start: HeadStartConfig = field(default_factory=HeadStartConfig)
    seed: int = 0
    device: str = "cpu"
    actor_device: str = "cpu"
    precision: str = "fp32"

    def actors_env(self) -> AtariEnvMaker:
        """The actors' env: the learners' rewards, on the actors' device."""
        return AtariEnvMaker(self.game, self.env, self.return_space, self.actor_device)

    def testing_env(self) -> AtariEnvMaker:
        """The testing env: raw rewards, on the learner's device (its network plays)."""
        return AtariEnvMaker(self.game, self.env, None, self.device)


def testing_spec(setup: AtariSetup) -> GymTesting | TorchRLTesting:
    """The paper's one testing env played batch-1 (``eval.num_envs=1``), else a batch of
    ``eval.num_envs`` games sharing ``eval.steps``."""
    seed = setup.seed + 10_000
    maker = setup.testing_env()
    if setup.eval.num_envs == 1:
        return GymTesting(maker.gym_env, seed)
    return TorchRLTesting(maker, setup.eval.num_envs, seed)


def build_modules(setup: AtariSetup) -> A3CModules:
    num_actions = len(minimal_action_set(setup.game))
    return make_a3c_modules(
        num_actions, setup.env.input_size, setup.env.frame_stack, device=setup.device
    )


def build_sil(setup: AtariSetup, modules: A3CModules, shared: SharedParameters) -> SILLearner:
    """The SIL learner, on its own copy of the network (its thread-specific parameters)."""
    sil = setup.sil
    local = copy.deepcopy(modules)
    memory = SILMemory(
        capacity=sil.capacity,
        frame_stack=setup.env.frame_stack,
        gamma=setup.return_space.gamma,
        value_transform=setup.return_space.value_transform,
        prioritized=sil.prioritized,
        alpha=sil.alpha,
        beta=sil.beta,
    )
    loss = SILLoss(
        local.actor,
        local.critic,
        value_coeff=sil.value_coeff,
        min_count=sil.min_count,
        advantage_clip=sil.advantage_clip,
        max_nlogp=sil.max_nlogp,
        entropy_coeff=sil.entropy_coeff,
    )
    options = setup.head_start
    # SILLoss runs local.actor on the same minibatch first: its logits serve both losses
    demo = (
        DemoSupervisedLoss(local.actor, demo_coeff=options.demo_coeff, reuse_logits=True)
        if options.demo_coeff
        else None
    )
    return SILLearner(
        memory,
        loss,
        shared,
        EpisodeQueue(),
        list(local.network.parameters()),
        batch_size=sil.batch_size,
        minibatches=sil.minibatches,
        min_size=sil.min_size,
        max_sample_ratio=sil.max_sample_ratio,
        rounds_per_update=sil.rounds_per_update,
        device=setup.device,
        mode=sil.mode,
        extra_losses=[] if demo is None else [demo],
        precision=setup.precision,
    )


def build_parts(setup: AtariSetup, modules: A3CModules, shared: SharedParameters) -> TrainingParts:
    space = setup.return_space
    loss = TBA3CLoss(
        modules.actor,
        modules.critic,
        entropy_coeff=setup.loss.entropy_coeff,
        critic_coeff=setup.loss.critic_coeff,
    ).make_value_estimator(
        gamma=space.gamma, value_transform=space.value_transform, compile=setup.loss.compile_targets
    )
    sil = build_sil(setup, modules, shared) if setup.sil.enabled else None
    options = setup.head_start
    # TBA3CLoss runs modules.actor on the same segment first: its logits serve both losses
    kl = (
        TransferKLLoss(
            modules.actor,
            kl_coeff=options.kl_coeff,
            kl_target=options.kl_target,
            reuse_logits=True,
        )
        if options.kl_coeff
        else None
    )
    demo = (
        next((x for x in sil.extra_losses if isinstance(x, DemoSupervisedLoss)), None)
        if sil
        else None
    )
    schedule = HeadStartSchedule(
        options,
        shared,
        modules.network.fc3.parameters(),
        setup.optim.alpha,
        kl,
        setup.optim.eps,
        demo_loss=demo,
    )
    return TrainingParts(
        network=modules.network,
        actor=modules.actor,
        loss_module=loss,
        make_env=setup.actors_env(),
        sil=sil,
        testing=testing_spec(setup),
        return_space=setup.return_space,
        extra_losses=[] if kl is None else [kl],
        schedule=schedule,
    )
