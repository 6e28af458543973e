"""Which demonstration episodes a run uses."""

from __future__ import annotations

from collections.abc import Sequence

from torchrl_saev.data.human_demos import PAPER_EPISODES
from torchrl_saev.envs.games import resolve_game


def demo_episodes(game: str, episodes: Sequence[int] | None = None) -> list[int]:
    """``episodes`` (demo ids in the game's ``demo.db``) when given, else the paper's for
    ``game``; a game the paper has no demonstrations for needs them given."""
    if episodes:
        return [int(e) for e in episodes]
    name = resolve_game(game)
    if name not in PAPER_EPISODES:
        raise ValueError(
            f"the paper has no demonstrations for {name} (only {sorted(PAPER_EPISODES)}): "
            "give the ids of your own recordings' demo.db (demos.episodes=[...])"
        )
    return list(PAPER_EPISODES[name])
