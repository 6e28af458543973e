"""The SIL replay memory D: one stored frame per transition, stacks rebuilt on sampling."""

from torchrl_saev.replay.frame_storage import FrameStackStorage, stack_offsets
from torchrl_saev.replay.sil_memory import SILMemory

__all__ = ["FrameStackStorage", "SILMemory", "stack_offsets"]
