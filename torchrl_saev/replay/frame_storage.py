"""A TorchRL storage that keeps one frame per transition and rebuilds frame stacks on read.

Storing the 4-frame stacks of 10^6 transitions at 88x88 takes ~31 GB; each frame
belongs to four consecutive stacks, so the storage keeps only the newest frame
of every stack plus ``stack_offset``, ``min(steps since the episode start,
frame_stack - 1)``. :meth:`FrameStackStorage.get` rebuilds the stacks: frame
``t - k`` for ``k <= offset``, the episode's first frame before that, which is
the reset fill of the environment and of the demonstrations.

Eviction: the storage is a FIFO ring, so the oldest transitions of a partially
overwritten episode survive without their predecessors. A stack never reads an
overwritten slot: the look-back is clamped to the oldest surviving transition,
whose frame then fills the missing slots (at most ``frame_stack - 1``
transitions per eviction boundary see this, and only until they are evicted
themselves). Evicting whole episodes instead would make the ring's length vary
and TorchRL's samplers draw from dead slots.
"""

from __future__ import annotations

import torch
from tensordict import NestedKey, TensorDictBase
from torchrl.data import LazyTensorStorage

from torchrl_saev.replay.torchrl_internals import last_write_index

#: key of the single stored frame, ``uint8 [H, W]``.
FRAME_KEY = "frame"
#: key of ``min(steps since the episode start, frame_stack - 1)``, ``uint8``.
STACK_OFFSET_KEY = "stack_offset"


def stack_offsets(episode_start: torch.Tensor, frame_stack: int) -> torch.Tensor:
    """``uint8 [T]`` offsets back to the episode start, capped at ``frame_stack - 1``.

    Args:
        episode_start: ``bool [T]``, True at the first step of every episode in
            the sequence (step 0 must be one).
        frame_stack: frames per stack.
    """
    if episode_start.ndim != 1 or not bool(episode_start[0]):
        raise ValueError(
            "episode_start must be a 1-D bool tensor that is True at step 0, got "
            f"shape {tuple(episode_start.shape)}"
        )
    steps = torch.arange(episode_start.numel())
    start = torch.where(episode_start, steps, torch.zeros_like(steps)).cummax(0).values
    return (steps - start).clamp_max(frame_stack - 1).to(torch.uint8)


class FrameStackStorage(LazyTensorStorage):
    """FIFO tensor storage of single frames whose reads return frame stacks.

    Items written must hold ``"frame"`` (``uint8 [H, W]``) and ``"stack_offset"``
    (see :func:`stack_offsets`) plus any per-transition fields; items read hold
    the same fields with the two replaced by ``pixels_key`` (``uint8
    [frame_stack, H, W]``, oldest frame first as in TorchRL's ``CatFrames``).

    Args:
        max_size: capacity in transitions.
        frame_stack: frames per rebuilt stack.
        pixels_key: key of the rebuilt stacks in the items read.
        device: device of the stored tensors.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl.data import TensorDictReplayBuffer
        >>> from torchrl_saev.replay.frame_storage import FrameStackStorage, stack_offsets
        >>> rb = TensorDictReplayBuffer(storage=FrameStackStorage(10, frame_stack=4))
        >>> start = torch.tensor([True, False, False])
        >>> frames = torch.arange(3, dtype=torch.uint8).view(3, 1, 1).expand(3, 2, 2)
        >>> _ = rb.extend(TensorDict(frame=frames, stack_offset=stack_offsets(start, 4),
        ...                          batch_size=[3]))
        >>> rb[2]["pixels"][:, 0, 0]
        tensor([0, 0, 1, 2], dtype=torch.uint8)
    """

    def __init__(
        self,
        max_size: int,
        *,
        frame_stack: int = 4,
        pixels_key: NestedKey = "pixels",
        device: torch.device | str = "cpu",
    ) -> None:
        if frame_stack < 1:
            raise ValueError(f"frame_stack must be >= 1, got {frame_stack}")
        super().__init__(max_size, device=device)
        self.frame_stack = frame_stack
        self.pixels_key = pixels_key

    def stored(self) -> TensorDictBase:
        """The rows written so far as stored (``"frame"``, ``"stack_offset"``, ...), as views."""
        # TorchRL's own get() (which this class overrides) reads the stored rows
        return super().get(slice(None))

    def newest_index(self) -> int | None:
        """Storage index of the newest transition, ``None`` before the first write."""
        return last_write_index(self)

    def oldest_index(self) -> int:
        """Storage index of the oldest surviving transition."""
        if len(self) < self.max_size:
            return 0
        # set() records the last written slot; the ring's oldest slot follows it
        return (self.newest_index() + 1) % self.max_size

    def stack_index(self, index: torch.Tensor) -> torch.Tensor:
        """Storage indices ``[*index.shape, frame_stack]`` of the frames of each stack."""
        return self._stack_index(self.stored(), index)

    def _stack_index(self, stored: TensorDictBase, index: torch.Tensor) -> torch.Tensor:
        offset = stored.get(STACK_OFFSET_KEY)[index].long()
        # predecessors still in the ring: evicted slots are never read
        surviving = (index - self.oldest_index()) % self.max_size
        offset = torch.minimum(offset, surviving)
        back = torch.arange(self.frame_stack - 1, -1, -1, device=index.device)
        back = torch.minimum(back, offset.unsqueeze(-1))
        return (index.unsqueeze(-1) - back) % self.max_size

    def _as_index_tensor(self, index) -> torch.Tensor:
        if isinstance(index, slice):
            return torch.arange(len(self))[index]
        index = torch.as_tensor(index, dtype=torch.long)
        if bool(((index < 0) | (index >= len(self))).any()):
            raise IndexError(
                f"FrameStackStorage index out of range [0, {len(self)}): {index.tolist()}"
            )
        return index

    def get(self, index) -> TensorDictBase:
        if not self.initialized:
            raise RuntimeError("FrameStackStorage.get: nothing has been written yet")
        index = self._as_index_tensor(index)
        stored = self.stored()
        data = stored.exclude(FRAME_KEY, STACK_OFFSET_KEY)[index]
        frames = stored.get(FRAME_KEY)
        source = self._stack_index(stored, index)
        # index_select on flat rows is ~3x faster than advanced indexing of uint8 frames
        stacks = frames.flatten(1).index_select(0, source.reshape(-1))
        data.set(self.pixels_key, stacks.view(*source.shape, *frames.shape[1:]))
        return data
