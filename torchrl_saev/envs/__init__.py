"""Atari environments whose frames match the human demonstrations."""

from torchrl_saev.envs.atari import make_atari_env, make_vector_atari_env
from torchrl_saev.envs.games import UnknownGameError, minimal_action_set, resolve_game

__all__ = [
    "UnknownGameError",
    "make_atari_env",
    "make_vector_atari_env",
    "minimal_action_set",
    "resolve_game",
]
