"""Builds the trainer's parts for an Atari game from the config."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch
from omegaconf import DictConfig
from torchrl.envs import EnvBase, TransformedEnv

from torchrl_saev.envs import make_vector_atari_env, minimal_action_set, resolve_game
from torchrl_saev.envs.atari import AtariFrames, make_gym_atari_env
from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import A3CModules, make_a3c_modules
from torchrl_saev.objectives import SILLoss, TBA3CLoss
from torchrl_saev.replay import SILMemory
from torchrl_saev.training.episodes import EpisodeQueue
from torchrl_saev.training.global_network import GlobalNetwork
from torchrl_saev.training.reward_shift import RewardShift
from torchrl_saev.training.sil_learner import SIL_MODES, SILLearner
from torchrl_saev.training.testing_score import GymTesting, TorchRLTesting
from torchrl_saev.training.trainer import TrainingParts


@dataclass(frozen=True)
class AtariEnvMaker:
    """A picklable ``make_env(num_envs=, seed=)`` for the actors' processes."""

    game: str
    input_size: int = 88
    frame_stack: int = 4
    episodic_life: bool = True
    noop_max: int = 30
    clip_rewards: bool = False
    reward_shift: float = 0.0
    device: str = "cpu"

    def __call__(self, *, num_envs: int, seed: int) -> EnvBase:
        env = make_vector_atari_env(
            self.game,
            num_envs,
            input_size=self.input_size,
            frame_stack=self.frame_stack,
            episodic_life=self.episodic_life,
            noop_max=self.noop_max,
            clip_rewards=self.clip_rewards,
            seed=seed,
            device=self.device,
        )
        if self.reward_shift:
            env = TransformedEnv(env, RewardShift(self.reward_shift))
        return env

    def gym_env(self) -> AtariFrames:
        """One env of the same game as a plain gymnasium env (raw rewards: the testing
        score never reads the learner's reward)."""
        return make_gym_atari_env(
            self.game,
            input_size=self.input_size,
            frame_stack=self.frame_stack,
            episodic_life=self.episodic_life,
            noop_max=self.noop_max,
        )


def learner_reward(reward: torch.Tensor, cfg: DictConfig) -> torch.Tensor:
    """Raw rewards as the actors' env hands them to the learners: ``sign(r)`` for plain
    A3C, then the optional shift ``r + c sign(r)``."""
    if cfg.algo.clip_rewards:
        reward = reward.sign()
    return reward + cfg.loss.reward_shift * reward.sign()


def env_maker(cfg: DictConfig, *, testing: bool = False) -> AtariEnvMaker:
    """The actors' env (clipped rewards for plain A3C), or the testing env (raw rewards,
    on the learner's device since the learner's network plays it)."""
    return AtariEnvMaker(
        game=resolve_game(cfg.game),
        input_size=cfg.env.input_size,
        frame_stack=cfg.env.frame_stack,
        episodic_life=cfg.env.episodic_life,
        noop_max=cfg.env.noop_max,
        clip_rewards=bool(cfg.algo.clip_rewards) and not testing,
        reward_shift=0.0 if testing else float(cfg.loss.reward_shift),
        device=str(cfg.device if testing else cfg.collector.device),
    )


def testing_spec(cfg: DictConfig) -> GymTesting | TorchRLTesting:
    """The paper's one testing env played batch-1 (``eval.num_envs=1``), else a batch of
    ``eval.num_envs`` games sharing ``eval.steps``."""
    seed = cfg.seed + 10_000
    maker = env_maker(cfg, testing=True)
    if cfg.eval.num_envs == 1:
        return GymTesting(maker.gym_env, seed)
    return TorchRLTesting(maker, cfg.eval.num_envs, seed)


def value_transform(cfg: DictConfig):
    """h for the TB algorithms, ``None`` for plain A3C."""
    return paper_value_transform() if cfg.algo.transformed else None


def build_modules(cfg: DictConfig) -> A3CModules:
    num_actions = len(minimal_action_set(resolve_game(cfg.game)))
    return make_a3c_modules(num_actions, cfg.env.input_size, cfg.env.frame_stack, device=cfg.device)


def build_sil(cfg: DictConfig, modules: A3CModules, network: GlobalNetwork) -> SILLearner:
    """The SIL learner, on its own copy of the network (its thread-specific parameters)."""
    sil = cfg.algo.sil
    if sil.mode not in SIL_MODES:
        raise ValueError(f"algo.sil.mode={sil.mode!r}; expected one of {SIL_MODES}")
    local = copy.deepcopy(modules)
    memory = SILMemory(
        capacity=sil.capacity,
        frame_stack=cfg.env.frame_stack,
        gamma=cfg.loss.gamma,
        value_transform=value_transform(cfg),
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
    return SILLearner(
        memory,
        loss,
        network,
        EpisodeQueue(),
        list(local.network.parameters()),
        batch_size=sil.batch_size,
        minibatches=sil.minibatches,
        min_size=sil.min_size,
        max_sample_ratio=sil.max_sample_ratio,
        rounds_per_update=sil.rounds_per_update,
        device=cfg.device,
    )


def build_parts(cfg: DictConfig, modules: A3CModules, network: GlobalNetwork) -> TrainingParts:
    loss = TBA3CLoss(
        modules.actor,
        modules.critic,
        entropy_coeff=cfg.loss.entropy_coeff,
        critic_coeff=cfg.loss.critic_coeff,
    ).make_value_estimator(gamma=cfg.loss.gamma, value_transform=value_transform(cfg))
    sil = build_sil(cfg, modules, network) if cfg.algo.sil.enabled else None
    return TrainingParts(
        network=modules.network,
        actor=modules.actor,
        loss_module=loss,
        make_env=env_maker(cfg),
        sil=sil,
        testing=testing_spec(cfg),
    )
