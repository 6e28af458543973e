"""The one error for settings that cannot work, with every problem found at once.

A leaf module: the checks live with what they check (``settings.py``, ``loggers.py``,
the trainer's loop), and each of those raises this one without importing the others.
"""

from __future__ import annotations


class SettingsError(ValueError):
    """Settings that cannot work; ``problems`` holds one line per key."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__(
            f"{len(self.problems)} invalid setting(s):\n"
            + "\n".join(f"  {p}" for p in self.problems)
        )


def raise_problems(problems: list[str]) -> None:
    """Raises a :class:`SettingsError` listing ``problems``, if there are any."""
    if problems:
        raise SettingsError(problems)
