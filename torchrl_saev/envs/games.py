"""Game names: "Pong", "MsPacman", "PongNoFrameskip-v4" and "ALE/Pong-v5" all mean Pong."""

from __future__ import annotations

import difflib
import functools
import re

import ale_py
import gymnasium as gym

from torchrl_saev.quiet import hide_ale_banner

gym.register_envs(ale_py)


class UnknownGameError(ValueError):
    """Raised for a game name that no ALE environment answers to."""


@functools.cache
def known_games() -> tuple[str, ...]:
    """CamelCase names of every ALE game with a ``<Game>NoFrameskip-v4`` id."""
    suffix = "NoFrameskip-v4"
    return tuple(
        sorted(i[: -len(suffix)] for i in gym.registry if i.endswith(suffix) and "/" not in i)
    )


def resolve_game(name: str) -> str:
    """The canonical CamelCase game name (e.g. ``"MsPacman"``) for ``name``.

    Raises:
        UnknownGameError: listing the closest valid names.
    """
    base = re.sub(r"^ALE/", "", name.strip())
    base = re.sub(r"(NoFrameskip)?-v\d+$", "", base)
    base = re.sub(r"_v\d+$", "", base.replace("NoFrameskip", ""))
    by_key = {g.lower(): g for g in known_games()}
    key = base.replace("_", "").replace("-", "").lower()
    if key in by_key:
        return by_key[key]
    close = difflib.get_close_matches(base, known_games(), n=5, cutoff=0.4)
    hint = ", ".join(close) if close else ", ".join(known_games()[:10]) + ", ..."
    raise UnknownGameError(f"unknown Atari game {name!r}; closest valid names: {hint}")


def gym_id(game: str) -> str:
    """The gymnasium id without frame skip or sticky actions (``MsPacmanNoFrameskip-v4``)."""
    return f"{resolve_game(game)}NoFrameskip-v4"


def make_game_env(game: str, **kwargs) -> gym.Env:
    """``gym.make`` of the game's :func:`gym_id`, without ALE's banner unless verbose
    (:mod:`torchrl_saev.quiet`): every process that makes an ALE, the spawned actors too,
    comes through here."""
    hide_ale_banner()
    return gym.make(gym_id(game), **kwargs)


@functools.cache
def minimal_action_set(game: str) -> tuple[int, ...]:
    """ALE action ids of the game's minimal action set, in the order env actions index it."""
    env = make_game_env(game)
    try:
        return tuple(a.value for a in env.unwrapped.ale.getMinimalActionSet())
    finally:
        env.close()


@functools.cache
def action_meanings(game: str) -> tuple[str, ...]:
    """Names of the minimal action set (``"NOOP"``, ``"FIRE"``, ``"UPRIGHT"`` ...)."""
    env = make_game_env(game)
    try:
        return tuple(env.unwrapped.get_action_meanings())
    finally:
        env.close()
