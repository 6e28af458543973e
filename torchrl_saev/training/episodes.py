"""Episode buffers of the actors and the shared episode queue of the SIL learner.

Each actor keeps the steps of its current episode (a life when life loss is
terminal) and, when it ends, puts the whole episode on the queue the SIL
learner drains into its memory (paper, section 3.1). Only the newest frame of
each observation stack is kept: the memory rebuilds the stacks itself.
"""

from __future__ import annotations

import queue

import torch
from tensordict import TensorDict, TensorDictBase


class EpisodeQueue:
    """Joins each actor's consecutive segments into finished episodes.

    Args:
        pixels_key: the stacked observation ``[*, frame_stack, H, W]``.
        actor_key: the actor index written by :class:`ActorIndex`.
        maxsize: bound of the queue; when the SIL learner falls behind, the
            oldest waiting episode is dropped rather than stalling the actors.
    """

    def __init__(self, pixels_key: str = "pixels", actor_key: str = "actor_id", maxsize: int = 256):
        self.pixels_key = pixels_key
        self.actor_key = actor_key
        self.queue: queue.Queue[TensorDict] = queue.Queue(maxsize=maxsize)
        self._open: dict[int, list[TensorDict]] = {}
        self.dropped = 0

    def _steps(self, segment: TensorDictBase) -> TensorDict:
        return TensorDict(
            {
                "pixels": segment[self.pixels_key][:, -1].clone(),
                "action": segment["action"].clone(),
                "reward": segment["next", "reward"].reshape(-1).clone(),
                "terminated": segment["next", "terminated"].reshape(-1).clone(),
            },
            batch_size=segment.shape,
        )

    def _put(self, episode: TensorDict) -> None:
        while True:
            try:
                self.queue.put_nowait(episode)
                return
            except queue.Full:
                try:
                    self.queue.get_nowait()
                    self.dropped += 1
                except queue.Empty:
                    pass

    def add_segment(self, segment: TensorDictBase) -> int:
        """Adds one actor's ``[t_max]`` segment; returns how many episodes it finished."""
        actor = int(segment[self.actor_key][0])
        steps = self._steps(segment)
        ends = segment["next", "done"].reshape(-1).nonzero().flatten().tolist()
        start = 0
        for end in ends:
            pieces = [*self._open.pop(actor, []), steps[start : end + 1]]
            self._put(torch.cat(pieces))
            start = end + 1
        if start < steps.shape[0]:
            self._open.setdefault(actor, []).append(steps[start:])
        return len(ends)

    def add_batch(self, batch: TensorDictBase) -> int:
        """Adds every actor segment of a collector batch ``[*actors, t_max]``."""
        segments = batch.reshape(-1, batch.shape[-1])
        return sum(self.add_segment(segments[i]) for i in range(segments.shape[0]))

    def drain(self) -> list[TensorDict]:
        """All finished episodes waiting in the queue."""
        episodes = []
        while True:
            try:
                episodes.append(self.queue.get_nowait())
            except queue.Empty:
                return episodes
