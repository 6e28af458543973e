"""The asynchronous actors: A3C's k actor-learners packed into a few processes.

``num_actors`` environments are split evenly over ``num_workers`` processes of
TorchRL's :class:`~torchrl.collectors.MultiAsyncCollector`; each process steps
its actors as one batched env and hands back one ``t_max`` segment per actor
(a ``[actors_per_worker, t_max]`` batch) as soon as it is ready.

On CPU the policy's parameters live in shared memory (the collector moves them
there, ``SharedMemWeightSyncScheme(atomic=False)``), so the learner's in-place
optimizer step is what the actors use for their very next action, as A3C's
actors read the global network; measured here, an explicit
``update_policy_weights_()`` costs ~5.6 ms, which at ~25 updates/s is a tenth
of a core for nothing. When the learner is on another device the weights are
pushed after every batch instead.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import MultiAsyncCollector
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.weight_update import SharedMemWeightSyncScheme

from torchrl_saev.training.actor_index import ActorIndex

EnvMaker = Callable[..., EnvBase]


def actor_env(make_env: EnvMaker, *, num_envs: int, first_actor: int, seed: int) -> EnvBase:
    """``num_envs`` actors as one batched env, each step tagged with its actor index."""
    return TransformedEnv(make_env(num_envs=num_envs, seed=seed), ActorIndex(first_actor))


def actors_per_worker(num_actors: int, num_workers: int) -> int:
    if num_workers < 1 or num_actors < num_workers or num_actors % num_workers:
        raise ValueError(
            f"collector.num_actors={num_actors} must be a positive multiple of "
            f"collector.num_workers={num_workers}"
        )
    return num_actors // num_workers


def whole_batches(total_steps: int, frames_per_batch: int) -> int:
    """``total_steps`` rounded up to whole batches: the collector yields whole batches
    either way, and TorchRL warns of a ``total_frames`` that is not a multiple."""
    return -(-total_steps // frames_per_batch) * frames_per_batch


def make_collector(
    make_env: EnvMaker,
    policy: TensorDictModuleBase,
    *,
    num_actors: int,
    num_workers: int,
    t_max: int,
    total_steps: int,
    seed: int,
    policy_device: str = "cpu",
) -> MultiAsyncCollector:
    """A collector yielding ``[actors_per_worker, t_max]`` batches until ``total_steps``."""
    per_worker = actors_per_worker(num_actors, num_workers)
    frames_per_batch = per_worker * t_max
    makers = [
        functools.partial(
            actor_env,
            make_env,
            num_envs=per_worker,
            first_actor=w * per_worker,
            seed=seed + w * per_worker,
        )
        for w in range(num_workers)
    ]
    collector = MultiAsyncCollector(
        makers,
        policy,
        frames_per_batch=frames_per_batch,
        total_frames=whole_batches(total_steps, frames_per_batch),
        policy_device=policy_device,
        storing_device="cpu",
        env_device="cpu",
        num_sub_threads=1,
        # our policies need no env-side transforms (no recurrent state)
        auto_register_policy_transforms=False,
        weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=False)},
    )
    collector.set_seed(seed)
    return collector
