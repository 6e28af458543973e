"""Settings the paper gives for one game only, applied whenever that game is chosen.

``conf/config.yaml`` reads them through the ``saev.per_game`` resolver, e.g.
``optim.eps: ${saev.per_game:${game},optim.eps,1.0e-5}``, so ``game=pong`` alone
runs with Pong's RMSProp epsilon; a value given on the command line replaces the
interpolation and wins, and a run's stored ``config.yaml`` (resolved) shows the
value used. A game's settings are added in :func:`game_settings` only.
"""

from __future__ import annotations

import functools
from typing import Any

from omegaconf import OmegaConf

RESOLVER = "saev.per_game"


@functools.cache
def game_settings() -> dict[str, dict[str, Any]]:
    """Canonical game name -> {dotted config key: the paper's value for that game}."""
    # built on first use: the demonstration ids live with the data code, which imports torchrl
    from torchrl_saev.data.human_demos import PAPER_EPISODES

    return {
        "Pong": {
            "optim.eps": 1.0e-4,  # Table 2
            "demos.episodes": list(PAPER_EPISODES["Pong"]),
        },
        "MsPacman": {"demos.episodes": list(PAPER_EPISODES["MsPacman"])},
    }


def per_game(game: str, key: str, default: Any) -> Any:
    """``game``'s value of ``key`` (any spelling ``resolve_game`` accepts), else ``default``."""
    from torchrl_saev.envs.games import UnknownGameError, resolve_game

    try:
        name = resolve_game(str(game))
    except UnknownGameError:
        # the run fails where it resolves the game, with resolve_game's message,
        # rather than here inside an interpolation
        return default
    value = game_settings().get(name, {}).get(key, default)
    # a list as a ListConfig (a copy): OmegaConf.resolve, as `--cfg job --resolve`
    # uses, cannot put a plain list in the node
    return OmegaConf.create(value) if isinstance(value, list | dict) else value


OmegaConf.register_new_resolver(RESOLVER, per_game, replace=True)
