"""The demonstration states pre-training learns from, with their returns."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict
from torchrl.data import ReplayBuffer
from torchrl.data.replay_buffers import RandomSampler, TensorStorage

from torchrl_saev.data import AtariHumanDemos
from torchrl_saev.data.sources import load_demo_source
from torchrl_saev.envs.games import minimal_action_set
from torchrl_saev.pretraining.config import PretrainJob


@dataclass
class DemoData:
    """Training and held-out states: ``pixels`` uint8 ``[N, 4, S, S]``, ``action`` int64
    ``[N]``, ``return`` float32 ``[N, 1]``. ``holdout`` is ``None`` without held-out episodes."""

    train: TensorDict
    holdout: TensorDict | None
    num_actions: int


def load_demos(job: PretrainJob) -> AtariHumanDemos:
    source = job.demos
    return load_demo_source(
        source.source,
        source.game,
        root=source.root,
        download=source.download,
        episodes=list(source.episodes),
        verify=source.verify,
    )


def build_data(job: PretrainJob) -> DemoData:
    """Loads the demonstrations and builds every 4-frame stack once.

    Stacks are precomputed (14.5k x 4 x 88 x 88 uint8 = 450 MB for MsPacman)
    because building a minibatch is then a single gather; see
    ``benchmarks/pretrain.py`` for the comparison with per-minibatch stacking.
    """
    game, episodes = job.game, list(job.demos.episodes)
    holdout = list(job.settings.holdout_episodes)
    unknown = sorted(set(holdout) - set(episodes))
    if unknown:
        raise ValueError(
            f"pretrain.holdout_episodes {unknown} are not among the demonstration episodes "
            f"{episodes} (demos.episodes)"
        )
    if set(holdout) >= set(episodes):
        raise ValueError(f"pretrain.holdout_episodes {holdout} leaves no episode to train on")
    demos = load_demos(job)
    num_actions = len(minimal_action_set(game))
    rows = demos.data
    action = rows["action"]
    if int(action.max()) >= num_actions or int(action.min()) < 0:
        raise ValueError(
            f"demonstration actions span [{int(action.min())}, {int(action.max())}], "
            f"outside {game}'s {num_actions} minimal actions"
        )
    returns = demos.returns(job.return_space)
    held = torch.isin(rows["episode"], torch.tensor(holdout, dtype=rows["episode"].dtype))
    decision = rows["mask"]  # the recorder's reset fill and post-terminal frames are no states

    def states(mask: torch.Tensor) -> TensorDict:
        idx = mask.nonzero().squeeze(-1)
        pixels = demos.frame_stacks(idx, input_size=job.input_size, frame_stack=job.frame_stack)
        return TensorDict(
            {"pixels": torch.as_tensor(pixels), "action": action[idx], "return": returns[idx]},
            batch_size=[len(idx)],
        )

    if holdout and not bool((decision & held).any()):
        raise ValueError(
            f"pretrain.holdout_episodes {holdout}: none was loaded (skipped: {demos.skipped})"
        )
    return DemoData(
        states(decision & ~held), states(decision & held) if holdout else None, num_actions
    )


def make_sampler(train: TensorDict, batch_size: int) -> ReplayBuffer:
    """Uniform minibatches (with replacement) over the training states, drawn from the
    global torch RNG so that a checkpoint's RNG state resumes the same sequence."""
    return ReplayBuffer(
        storage=TensorStorage(train), sampler=RandomSampler(), batch_size=batch_size
    )
