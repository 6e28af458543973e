"""The root of what the library keeps for a user between runs (downloaded demonstrations,
their decoded memory maps, pre-trained checkpoints): ``$XDG_CACHE_HOME/torchrl_saev``, else
``~/.cache/torchrl_saev``, so that one variable moves all of it (each part also has a
variable of its own)."""

from __future__ import annotations

import os
from pathlib import Path


def user_cache_root() -> Path:
    """``$XDG_CACHE_HOME/torchrl_saev``, else ``~/.cache/torchrl_saev``."""
    return Path(os.environ.get("XDG_CACHE_HOME") or "~/.cache").expanduser() / "torchrl_saev"
