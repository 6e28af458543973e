"""Turning 60 Hz play into the demonstrations' states: one state per 4-frame window.

A state holds what the public data holds (and what an agent with frame skip 4
sees): the max of the window's last two RGB frames as an 84x84 grey image, the
action pressed on the window's first frame, the game points summed over the
window, whether a life was lost in it (life loss counts as terminal, as in the
original collection), the lives left and the emulator state at its end.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

import numpy as np

from torchrl_saev.envs.frames import observe

FRAMES_PER_STATE = 4


@dataclass(frozen=True)
class RecordedEpisode:
    """One played episode, ready for :class:`~torchrl_saev.recording.writer.DemoWriter`.

    ``images`` uint8 ``[N,84,84]``, ``actions`` uint8 ``[N]``, ``rewards`` float32 ``[N]``,
    ``terminal`` uint8 ``[N]``, ``lives`` int32 ``[N]``, ``full_state`` uint8 ``[N,W]``
    (serialized ALE states, zero-padded to the longest, ``W`` = ``full_state_size``).
    """

    images: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminal: np.ndarray
    lives: np.ndarray
    full_state: np.ndarray
    num_actions: int
    total_steps: int
    start_time: dt.datetime
    end_time: dt.datetime
    quit: bool

    @property
    def size(self) -> int:
        return len(self.actions)

    @property
    def total_reward(self) -> float:
        return float(self.rewards.sum(dtype=np.float64))


class EpisodeMemory:
    """Collects frames and stores one state per ``FRAMES_PER_STATE`` frames.

    Example:
        >>> import numpy as np
        >>> memory = EpisodeMemory(lives=3)
        >>> black = np.zeros((210, 160, 3), np.uint8)
        >>> for t in range(8):
        ...     memory.add_frame(black, action=t, reward=1.0, lives=3, state=lambda: b"s")
        >>> memory.actions, memory.rewards
        ([0, 4], [4.0, 4.0])
    """

    def __init__(self, lives: int) -> None:
        self.images: list[np.ndarray] = []
        self.actions: list[int] = []
        self.rewards: list[float] = []
        self.terminal: list[bool] = []
        self.lives: list[int] = []
        self.states: list[bytes] = []
        self.frames = 0
        self._lives = lives
        self._previous: np.ndarray | None = None
        self._last: np.ndarray | None = None
        self._window: list[int] = []
        self._window_reward = 0.0
        self._life_lost = False

    def add_frame(self, rgb: np.ndarray, *, action: int, reward: float, lives: int, state) -> None:
        """Adds the frame ``rgb`` shown after playing ``action``.

        ``state`` is a callable returning the serialized emulator state; it is
        called only at a window's end, so cloning costs once per state.
        """
        self._previous, self._last = self._last, rgb
        self._window.append(action)
        self._window_reward += reward
        self._life_lost |= lives < self._lives
        self._lives = lives
        self.frames += 1
        if len(self._window) == FRAMES_PER_STATE:
            self._store(terminal=self._life_lost, state=state())

    def finish(self, state) -> None:
        """Ends the episode: stores a partly filled window and marks the last state terminal.

        The partial window is kept so no frame's reward is lost (the stored
        rewards then sum to the episode score); a quit, a time-out and a game
        over all end in a terminal state, as in the original collection.
        """
        if self._window:
            self._store(terminal=True, state=state())
        elif self.terminal:
            self.terminal[-1] = True

    def episode(
        self, *, num_actions: int, start_time: dt.datetime, end_time: dt.datetime, quit: bool
    ) -> RecordedEpisode:
        """The stored states as arrays with the episode's metadata."""
        width = max((len(s) for s in self.states), default=0)
        full_state = np.zeros((len(self.states), width), np.uint8)
        for row, state in zip(full_state, self.states, strict=True):
            row[: len(state)] = np.frombuffer(state, np.uint8)
        return RecordedEpisode(
            images=np.stack(self.images) if self.images else np.zeros((0, 84, 84), np.uint8),
            actions=np.asarray(self.actions, np.uint8),
            rewards=np.asarray(self.rewards, np.float32),
            terminal=np.asarray(self.terminal, np.uint8),
            lives=np.asarray(self.lives, np.int32),
            full_state=full_state,
            num_actions=num_actions,
            total_steps=self.frames,
            start_time=start_time,
            end_time=end_time,
            quit=quit,
        )

    def _store(self, *, terminal: bool, state: bytes) -> None:
        previous = self._last if self._previous is None else self._previous
        self.images.append(observe(previous, self._last))
        self.actions.append(self._window[0])
        self.rewards.append(self._window_reward)
        self.terminal.append(terminal)
        self.lives.append(self._lives)
        self.states.append(state)
        self._window = []
        self._window_reward = 0.0
        self._life_lost = False
