"""Keyboard -> game action: arrow keys and space combine into ALE's compound actions.

ALE names a compound action by its parts in a fixed order, vertical then
horizontal then FIRE (``UPRIGHT``, ``DOWNLEFTFIRE``, ``RIGHTFIRE``), so the held
keys are joined in that order and looked up in the game's minimal action set.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable

import pygame

from torchrl_saev.envs.games import action_meanings

KEY_PARTS: dict[int, str] = {
    pygame.K_UP: "UP",
    pygame.K_DOWN: "DOWN",
    pygame.K_LEFT: "LEFT",
    pygame.K_RIGHT: "RIGHT",
    pygame.K_SPACE: "FIRE",
}


def held_parts(keys: Iterable[int]) -> tuple[str, ...]:
    """The action parts of the held ``keys`` in ALE's naming order; other keys are ignored.

    Opposite directions cancel, as on a joystick that cannot be pushed both ways.
    """
    parts = {KEY_PARTS[k] for k in keys if k in KEY_PARTS}
    ordered = []  # vertical, horizontal, FIRE: ALE spells UPRIGHT, never RIGHTUP
    for first, second in (("UP", "DOWN"), ("LEFT", "RIGHT")):
        if (first in parts) != (second in parts):
            ordered.append(first if first in parts else second)
    if "FIRE" in parts:
        ordered.append("FIRE")
    return tuple(ordered)


class Keymap:
    """Maps held pygame keys to an index into ``game``'s minimal action set.

    A combination the game lacks falls back to its largest part the game has
    (UP+FIRE in Pong, which has no UP, plays FIRE); no mapped key is NOOP.

    Example:
        >>> import pygame
        >>> Keymap("MsPacman").meaning({pygame.K_UP, pygame.K_RIGHT})
        'UPRIGHT'
    """

    def __init__(self, game: str) -> None:
        self.meanings = action_meanings(game)
        self._index = {name: i for i, name in enumerate(self.meanings)}
        if "NOOP" not in self._index:
            raise ValueError(f"game {game!r} has no NOOP in its action set {self.meanings}")

    def action(self, keys: Iterable[int]) -> int:
        """Index into the minimal action set for the held ``keys``."""
        parts = held_parts(keys)
        for size in range(len(parts), 0, -1):
            for combo in itertools.combinations(parts, size):
                name = "".join(combo)
                if name in self._index:
                    return self._index[name]
        return self._index["NOOP"]

    def meaning(self, keys: Iterable[int]) -> str:
        """Name of the action the held ``keys`` play, e.g. ``"UPRIGHT"``."""
        return self.meanings[self.action(keys)]
