"""Where the session's keyboard events come from: the real keyboard or a script.

Both go through pygame's event queue, so a scripted run exercises the same
event handling as a person playing; a script only posts the events.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from typing import Protocol

import pygame


class KeySource(Protocol):
    """Returns the pygame events of display tick ``tick`` (0, 1, 2, ...)."""

    def events(self, tick: int) -> list[pygame.event.Event]: ...


class KeyboardKeys:
    """The events a person produces in the pygame window."""

    def events(self, tick: int) -> list[pygame.event.Event]:
        return pygame.event.get()


class ScriptedKeys:
    """Posts scripted key presses into pygame's queue at given display ticks.

    Args:
        script: ``(tick, key, down)`` triples; ``key`` is a pygame key name
            (``"right"``, ``"up"``, ``"space"``, ``"p"``, ``"escape"``) and
            ``down`` is True for a press, False for a release.

    Example:
        >>> keys = ScriptedKeys([(0, "right", True), (100, "q", True)])
    """

    def __init__(self, script: Sequence[tuple[int, str, bool]]) -> None:
        pygame.init()  # key names resolve to codes only once pygame is initialised
        self._by_tick: dict[int, list[tuple[int, bool]]] = defaultdict(list)
        for tick, name, down in script:
            try:
                code = pygame.key.key_code(name)
            except ValueError as err:
                raise ValueError(
                    f"script entry {(tick, name, down)}: unknown key {name!r}"
                ) from err
            self._by_tick[tick].append((code, down))

    def events(self, tick: int) -> list[pygame.event.Event]:
        for code, down in self._by_tick.get(tick, ()):
            kind = pygame.KEYDOWN if down else pygame.KEYUP
            pygame.event.post(pygame.event.Event(kind, key=code))
        return pygame.event.get()
