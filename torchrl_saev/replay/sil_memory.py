"""The replay memory D of self-imitation learning (SIL).

Finished episodes arrive from the actors (and, with pre-training, the human
demonstrations are loaded before training); their Monte-Carlo returns ``G`` are
computed on arrival and every transition ``(s, a, G)`` is kept in a FIFO of
``capacity`` transitions. The SIL learner samples minibatches from it, in its
own thread, and with prioritized sampling writes back ``(G - V)+``.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import NestedKey, TensorDict, TensorDictBase
from torchrl.data import (
    PrioritizedSampler,
    RandomSampler,
    RoundRobinWriter,
    TensorDictReplayBuffer,
)
from torchrl.modules import ValueTransform

from torchrl_saev.artefacts.checkpoint import CheckpointError, atomic_write
from torchrl_saev.envs.frames import resize_to_input
from torchrl_saev.functional import transformed_episode_return
from torchrl_saev.replay.frame_storage import (
    FRAME_KEY,
    STACK_OFFSET_KEY,
    FrameStackStorage,
    stack_offsets,
)
from torchrl_saev.replay.torchrl_internals import (
    read_priorities,
    set_last_write_index,
    write_priorities,
)

_STATE_VERSION = 1


def _starts_after_terminal(terminated: torch.Tensor) -> torch.Tensor:
    """Episode starts of a sequence of single frames: step 0 and every step after a terminal."""
    start = torch.ones_like(terminated)
    start[1:] = terminated[:-1]
    return start


def _starts_from_stacks(stacks: torch.Tensor) -> torch.Tensor:
    """Episode starts read off environment stacks ``[T, S, H, W]``.

    A stack continues the previous one when its first ``S - 1`` frames are the
    previous stack's last ``S - 1``; anywhere else the environment restarted it,
    which must have been the reset fill (the first frame repeated) for the
    stack to be rebuilt from single frames.
    """
    start = torch.ones(stacks.shape[0], dtype=torch.bool)
    previous, current = stacks[:-1, 1:].flatten(1), stacks[1:, :-1].flatten(1)
    start[1:] = (previous != current).any(-1)
    restarted = stacks[start]
    not_filled = (restarted != restarted[:, -1:]).flatten(1).any(-1)
    if bool(not_filled.any()):
        step = int(start.nonzero()[not_filled][0])
        raise ValueError(
            f"pixels stack at step {step} neither continues the previous stack nor is a "
            "reset fill (its frames differ); SILMemory can only rebuild stacks that "
            "restart by repeating the episode's first frame"
        )
    return start


class SILMemory:
    r"""FIFO replay memory of ``(s, a, G)`` for SIL, built on TorchRL's replay buffer.

    Each transition stores one frame (the newest of its stack) in a
    :class:`~torchrl_saev.replay.frame_storage.FrameStackStorage`; stacks are
    rebuilt when sampled and never reach across an episode start (see that
    module for what happens at the FIFO's eviction boundary). On arrival an
    episode gets its returns from
    :func:`~torchrl_saev.functional.transformed_episode_return`:

    .. math::
        G_T = h(r_T), \qquad G_t = h\big(r_t + \gamma\, h^{-1}(G_{t+1})\big)

    with ``h`` the memory's ``value_transform`` (the identity when ``None``:
    plain discounted returns, for A3C+SIL). Sampling is uniform, or with
    ``prioritized=True`` proportional to :math:`(p + \epsilon)^\alpha` through
    TorchRL's :class:`~torchrl.data.PrioritizedSampler`, where the learner sets
    :math:`p = (G - V)^+` after each minibatch with :meth:`update_priority`
    and new transitions enter with the largest priority seen so far.

    All public methods take one lock, so actors may add episodes while the SIL
    learner samples in another thread.

    Args:
        capacity: transitions kept (the paper's 10^6); the oldest are dropped first.

    Keyword Args:
        frame_stack: frames per sampled stack.
        gamma: discount factor of the returns.
        value_transform: ``h`` of the returns (``paper_value_transform()`` for the
            TB algorithms), ``None`` for plain returns.
        prioritized: prioritized instead of uniform sampling.
        alpha: priority exponent of the prioritized sampler.
        beta: importance-sampling exponent; samples carry ``"priority_weight"``.
        priority_eps: added to every priority so transitions with ``(G - V)+ = 0``
            keep a chance to be drawn again (the SIL code floors priorities at 1e-6).
        pixels_key, action_key, return_key, is_demo_key: keys of the sampled
            batch (``pixels_key`` and ``action_key`` are also read from episodes).
        reward_key, terminated_key: keys read from episodes, at the root or
            under ``"next"`` as in TorchRL rollouts.
        device: device of sampled batches (storage stays on CPU).
        generator: random generator of the sampler, for reproducible batches.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_saev.functional import paper_value_transform
        >>> from torchrl_saev.replay import SILMemory
        >>> memory = SILMemory(1000, value_transform=paper_value_transform())
        >>> episode = TensorDict(
        ...     pixels=torch.randint(256, (10, 88, 88), dtype=torch.uint8),
        ...     action=torch.randint(6, (10,)),
        ...     reward=torch.ones(10),
        ...     terminated=torch.arange(10) == 9,
        ...     batch_size=[10],
        ... )
        >>> _ = memory.add_episode(episode)
        >>> batch = memory.sample(32)
        >>> batch["pixels"].shape, batch["return"].shape, batch["index"].shape
        (torch.Size([32, 4, 88, 88]), torch.Size([32, 1]), torch.Size([32]))
    """

    def __init__(
        self,
        capacity: int = 10**6,
        *,
        frame_stack: int = 4,
        gamma: float = 0.99,
        value_transform: ValueTransform | None = None,
        prioritized: bool = False,
        alpha: float = 0.6,
        beta: float = 0.4,
        priority_eps: float = 1e-6,
        pixels_key: NestedKey = "pixels",
        action_key: NestedKey = "action",
        return_key: NestedKey = "return",
        is_demo_key: NestedKey = "is_demo",
        reward_key: NestedKey = "reward",
        terminated_key: NestedKey = "terminated",
        device: torch.device | str | None = None,
        generator: torch.Generator | None = None,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"SILMemory capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.frame_stack = frame_stack
        self.gamma = gamma
        self.value_transform = value_transform
        self.prioritized = prioritized
        self.pixels_key, self.action_key = pixels_key, action_key
        self.return_key, self.is_demo_key = return_key, is_demo_key
        self.reward_key, self.terminated_key = reward_key, terminated_key
        self.device = None if device is None else torch.device(device)
        self.storage = FrameStackStorage(capacity, frame_stack=frame_stack, pixels_key=pixels_key)
        sampler = (
            PrioritizedSampler(capacity, alpha=alpha, beta=beta, eps=priority_eps)
            if prioritized
            else RandomSampler()
        )
        # generations let a priority update skip slots overwritten since they were sampled
        writer = RoundRobinWriter(track_generations=prioritized)
        self._buffer = TensorDictReplayBuffer(
            storage=self.storage, sampler=sampler, writer=writer, generator=generator
        )
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self.storage)

    @property
    def frame_shape(self) -> tuple[int, int] | None:
        """``(H, W)`` of the stored frames, ``None`` before the first episode."""
        if not self.storage.initialized:
            return None
        return tuple(self.storage.stored().get(FRAME_KEY).shape[1:])

    @property
    def demo_fraction(self) -> float:
        """Share of demonstration transitions among those in the memory."""
        with self._lock:
            n = len(self.storage)
            if n == 0:
                return 0.0
            is_demo = self.storage.stored().get(self.is_demo_key)
            return is_demo.float().mean().item()

    def _episode_get(self, episode: TensorDictBase, key: NestedKey) -> torch.Tensor:
        value = episode.get(key, None)
        if value is None:
            value = episode.get(("next", key) if isinstance(key, str) else ("next", *key), None)
        if value is None:
            raise KeyError(
                f"SILMemory.add_episode: episode has no {key!r} (nor ('next', {key!r})); "
                f"keys are {sorted(map(str, episode.keys(True, True)))}"
            )
        return value

    def _frames_and_starts(self, pixels: torch.Tensor, terminated: torch.Tensor):
        if pixels.dtype != torch.uint8:
            raise TypeError(f"SILMemory: {self.pixels_key!r} must be uint8, got {pixels.dtype}")
        if pixels.ndim == 4:
            if pixels.shape[1] != self.frame_stack:
                raise ValueError(
                    f"SILMemory: {self.pixels_key!r} stacks have {pixels.shape[1]} frames, "
                    f"the memory rebuilds {self.frame_stack}"
                )
            return pixels[:, -1], _starts_from_stacks(pixels)
        if pixels.ndim == 3:
            return pixels, _starts_after_terminal(terminated)
        raise ValueError(
            f"SILMemory: {self.pixels_key!r} must be [T, {self.frame_stack}, H, W] stacks or "
            f"[T, H, W] frames, got shape {tuple(pixels.shape)}"
        )

    def _check_frame_shape(self, frames: torch.Tensor) -> None:
        expected = self.frame_shape
        if expected is not None and tuple(frames.shape[1:]) != expected:
            raise ValueError(
                f"SILMemory: frames are {tuple(frames.shape[1:])}, the memory holds {expected}"
            )

    def add_episode(self, episode: TensorDictBase, *, is_demo: bool | None = None) -> torch.Tensor:
        """Appends a finished episode and returns the storage indices it was written to.

        Args:
            episode: TensorDict with batch ``[T]`` holding ``pixels`` (``uint8``
                ``[T, frame_stack, H, W]`` environment stacks, of which the last
                frame is kept, or ``[T, H, W]`` single frames), ``action``
                ``[T]``, ``reward`` ``[T]``/``[T, 1]`` and ``terminated``
                ``[T]``/``[T, 1]`` (True after a terminal step; returns restart
                there, and a cut-off end is treated as in
                :func:`~torchrl_saev.functional.transformed_episode_return`).
                Stacks restart where the given stacks restart; single frames
                restart at step 0 and after every terminal step.
            is_demo: marks the episode as a demonstration; ``None`` reads the
                ``is_demo`` key of the episode, or ``False`` when absent.
        """
        if episode.batch_dims != 1 or episode.numel() == 0:
            raise ValueError(
                f"SILMemory.add_episode expects a non-empty TensorDict with batch [T], "
                f"got batch size {tuple(episode.batch_size)}"
            )
        length = episode.shape[0]
        reward = self._episode_get(episode, self.reward_key).reshape(length, 1).float()
        terminated = self._episode_get(episode, self.terminated_key).reshape(length, 1).bool()
        action = self._episode_get(episode, self.action_key).reshape(length).long()
        frames, starts = self._frames_and_starts(
            self._episode_get(episode, self.pixels_key), terminated[:, 0]
        )
        if is_demo is None:
            flag = episode.get(self.is_demo_key, None)
            demo = torch.zeros(length, dtype=torch.bool) if flag is None else flag.reshape(length)
        else:
            demo = torch.full((length,), bool(is_demo))
        returns = transformed_episode_return(
            reward, terminated, gamma=self.gamma, value_transform=self.value_transform
        )
        data = TensorDict(batch_size=[length])
        data.set(FRAME_KEY, frames.contiguous())
        data.set(STACK_OFFSET_KEY, stack_offsets(starts, self.frame_stack))
        data.set(self.action_key, action)
        data.set(self.return_key, returns)
        data.set(self.is_demo_key, demo.bool())
        # an episode longer than D keeps its end, like a FIFO fed step by step would
        data = data[-self.capacity :]
        with self._lock:
            self._check_frame_shape(frames)
            return self._buffer.extend(data)

    def add_demonstrations(self, demos: TensorDictBase, input_size: int) -> int:
        """Adds the human demonstrations and returns the number of transitions added.

        Args:
            demos: rows of single ``uint8 [N, 84, 84]`` frames with ``action``,
                ``reward`` and ``terminated``, optionally ``episode`` (the source
                episode id; rows of one episode are consecutive) and ``mask``
                (the ``data`` of :class:`~torchrl_saev.data.AtariHumanDemos`).
                Only ``mask``-ed rows, the player's decisions, enter the memory:
                the others (reset fill copies, the frame after a life loss) have
                no action to imitate. Each episode is added with
                :meth:`add_episode` (``is_demo=True``), so returns and stacks
                restart at every terminal step and at episode changes.
            input_size: network input size; frames are area-resized to it with
                :func:`~torchrl_saev.envs.frames.resize_to_input`.
        """
        if demos.batch_dims != 1:
            raise ValueError(
                f"SILMemory.add_demonstrations expects rows [N], got {tuple(demos.batch_size)}"
            )
        mask = demos.get("mask", None)
        if mask is not None:
            # the dropped rows sit after a terminal or before a segment's first decision,
            # so the kept rows' stacks and returns are those of the full rows
            demos = demos[mask.reshape(-1).bool()]
        if demos.numel() == 0:
            return 0
        episode = demos.get("episode", None)
        ends = torch.zeros(demos.shape[0], dtype=torch.bool)
        ends[-1] = True
        if episode is not None:
            episode = episode.reshape(-1)
            ends[:-1] |= episode[1:] != episode[:-1]
        added, begin = 0, 0
        for end in (ends.nonzero()[:, 0] + 1).tolist():
            segment = demos[begin:end].clone(recurse=False)
            pixels = np.ascontiguousarray(segment.get(self.pixels_key).numpy())
            segment.set(self.pixels_key, torch.from_numpy(resize_to_input(pixels, input_size)))
            added += len(self.add_episode(segment, is_demo=True))
            begin = end
        return added

    def sample(self, batch_size: int) -> TensorDictBase:
        """Samples ``batch_size`` transitions.

        Returns:
            TensorDict ``[B]`` with ``pixels`` ``uint8 [B, frame_stack, H, W]``,
            ``action`` ``[B]``, ``return`` ``[B, 1]``, ``is_demo`` ``[B]`` and
            ``index`` ``[B]``; prioritized memories add ``priority_weight``
            ``[B]`` (importance weights) and ``index_generation`` ``[B]``.
        """
        with self._lock:
            if len(self.storage) == 0:
                raise RuntimeError("SILMemory.sample: the memory is empty")
            batch = self._buffer.sample(batch_size)
        if self.device is not None:
            batch = batch.to(self.device, non_blocking=True)
        return batch

    def update_priority(
        self,
        index: torch.Tensor,
        priority: torch.Tensor,
        *,
        generation: torch.Tensor | None = None,
    ) -> None:
        """Sets the priorities of sampled transitions, ``(G - V)+`` in SIL.

        Args:
            index: the batch's ``"index"``.
            priority: one value per index; negative values are clamped to 0.
            generation: the batch's ``"index_generation"``; when given, slots
                overwritten by new episodes since the batch was sampled keep
                their (new) priority.
        """
        if not self.prioritized:
            raise RuntimeError(
                "SILMemory.update_priority needs a memory built with prioritized=True"
            )
        index = torch.as_tensor(index, device="cpu").reshape(-1).long()
        priority = torch.as_tensor(priority, device="cpu").detach().reshape(-1).float()
        if priority.numel() != index.numel():
            raise ValueError(
                f"SILMemory.update_priority: {priority.numel()} priorities for "
                f"{index.numel()} indices"
            )
        with self._lock:
            if generation is not None:
                current = self._buffer.writer.generations_of(index)
                fresh = current == torch.as_tensor(generation, device="cpu").reshape(-1)
                index, priority = index[fresh], priority[fresh]
            if index.numel():
                self._buffer.update_priority(index, priority.clamp_min(0))

    def state_dict(self) -> dict[str, Any]:
        """Contents, write position and priorities as tensors and plain values.

        The tensors of a full memory share memory with it (copying 7.7 GB for a
        checkpoint would double the footprint): save them before adding more.
        """
        with self._lock:
            return self._state_dict()

    def _state_dict(self) -> dict[str, Any]:
        n = len(self.storage)
        state: dict[str, Any] = {
            "version": _STATE_VERSION,
            "capacity": self.capacity,
            "frame_stack": self.frame_stack,
            "prioritized": self.prioritized,
            "length": n,
            "last_cursor": -1 if n == 0 else self.storage.newest_index(),
            "writer": self._buffer.writer.state_dict(),
        }
        if n:
            # a full memory's rows are views of the storage, the others are copied
            stored = self.storage.stored()
            stored = stored if n == self.capacity else stored.clone()
            state["storage"] = stored.to_dict()
        if self.prioritized:
            state["priority"] = self._priority_state(n)
        return state

    def _priority_state(self, n: int) -> dict[str, Any]:
        tree, (max_priority, max_index) = read_priorities(self._buffer.sampler, n)
        return {
            # the trees hold (p + eps) ** alpha, restored as is
            "tree": tree,
            "max_priority": None if max_priority is None else float(max_priority),
            "max_index": None if max_index is None else int(max_index),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores a :meth:`state_dict` into this (empty or not) memory."""
        for name in ("capacity", "frame_stack", "prioritized"):
            if state.get(name) != getattr(self, name):
                raise ValueError(
                    f"SILMemory.load_state_dict: saved {name}={state.get(name)!r}, this memory "
                    f"has {name}={getattr(self, name)!r}"
                )
        if state.get("version") != _STATE_VERSION:
            raise ValueError(f"SILMemory state version {state.get('version')!r} is not supported")
        with self._lock:
            self._buffer.empty()
            n = state["length"]
            if n:
                data = TensorDict(state["storage"], batch_size=[n])
                self._buffer.extend(data, update_priority=False)
                set_last_write_index(self.storage, state["last_cursor"])
            self._buffer.writer.load_state_dict(state["writer"])
            if self.prioritized and n:
                self._load_priority_state(state["priority"])

    def _load_priority_state(self, priority: dict[str, Any]) -> None:
        if priority["max_priority"] is None:
            max_priority = None
        else:
            max_priority = (
                torch.tensor(priority["max_priority"]),
                torch.tensor(priority["max_index"]),
            )
        write_priorities(self._buffer.sampler, priority["tree"], max_priority)

    def save(self, path: str | os.PathLike) -> Path:
        """Atomically writes the memory to ``path`` (a temp file renamed over it).

        Adds and samples wait until the file is written: a full memory is saved
        without copying it, so it must not change meanwhile.
        """
        with self._lock:
            state = self._state_dict()
            return atomic_write(path, lambda f: torch.save(state, f))

    def load(self, path: str | os.PathLike) -> None:
        """Restores a memory written by :meth:`save`, without unpickling code."""
        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"SIL memory file {path} does not exist")
        try:
            # mmap: a 7.7 GB file is copied into the storage without a second full copy
            state = torch.load(path, map_location="cpu", weights_only=True, mmap=True)
        except Exception as err:  # torch raises several types for a torn or foreign file
            raise CheckpointError(f"SIL memory file {path} cannot be read: {err}") from err
        self.load_state_dict(state)
