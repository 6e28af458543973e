"""Shared fixtures: the read-only human demonstrations, a per-session memmap cache, and
whether ``torch.compile`` works here."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# the configs' schema in Hydra's ConfigStore, for the tests that compose conf/ by its path
import torchrl_saev.settings.packaged_conf  # noqa: F401

# <repo>/../shared/atari_human_demo, i.e. /work/shared/atari_human_demo in the project's setup
_DEFAULT_DEMO_ROOT = Path(__file__).resolve().parents[1].parent / "shared" / "atari_human_demo"


@pytest.fixture(scope="session")
def demo_root() -> Path:
    """The public demonstrations (``$TORCHRL_SAEV_DEMO_ROOT``); never written to.

    Tests that use it fail, not skip, when the data is missing.
    """
    root = Path(os.environ.get("TORCHRL_SAEV_DEMO_ROOT", _DEFAULT_DEMO_ROOT))
    assert (root / "MsPacmanNoFrameskip_v4" / "demo.db").is_file(), (
        f"human demonstrations not found under {root}; set TORCHRL_SAEV_DEMO_ROOT"
    )
    return root


@pytest.fixture(scope="session")
def demo_cache(tmp_path_factory) -> Path:
    """Memory-map cache shared by the session's loads of the public demonstrations."""
    return tmp_path_factory.mktemp("demo_memmap")


@pytest.fixture(scope="session")
def mspacman_demos(demo_root, demo_cache):
    """MsPacman's eight demonstrations, decoded once per session."""
    from torchrl_saev.data import PAPER_EPISODES, AtariHumanDemos

    return AtariHumanDemos(
        "MsPacman", root=demo_root, episodes=PAPER_EPISODES["MsPacman"], cache_dir=demo_cache
    )


@pytest.fixture(scope="session")
def compile_available() -> None:
    """Skips the test where ``torch.compile`` cannot run (no C++ compiler and the like)."""
    import torch

    try:
        torch.compile(lambda x: x + 1)(torch.zeros(1))
    except Exception as err:  # torch.compile raises many types
        pytest.skip(f"torch.compile is unavailable here: {err}")
