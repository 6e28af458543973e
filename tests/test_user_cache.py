"""Where the library keeps a user's files between runs: one variable, ``XDG_CACHE_HOME``,
moves the downloaded demonstrations, their memory maps and the pre-trained checkpoints
together; each part's own variable still wins."""

from __future__ import annotations

from pathlib import Path

import pytest

from torchrl_saev.data import human_demos, layout
from torchrl_saev.pretraining import cache

DEFAULTS = {
    "atari_human_demo": (layout.default_root, layout.ROOT_ENV),
    "memmap": (human_demos.default_cache_dir, human_demos.CACHE_ENV),
    "pretrain": (cache.default_cache_dir, cache.CACHE_ENV),
}


@pytest.fixture
def no_variables(monkeypatch: pytest.MonkeyPatch) -> pytest.MonkeyPatch:
    for name in ("XDG_CACHE_HOME", *(env for _, env in DEFAULTS.values())):
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


def test_every_cache_follows_xdg_cache_home(tmp_path: Path, no_variables) -> None:
    no_variables.setenv("HOME", str(tmp_path / "home"))
    for part, (default, _) in DEFAULTS.items():
        assert default() == tmp_path / "home" / ".cache" / "torchrl_saev" / part
    no_variables.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    for part, (default, _) in DEFAULTS.items():
        assert default() == tmp_path / "xdg" / "torchrl_saev" / part


def test_each_parts_own_variable_wins(tmp_path: Path, no_variables) -> None:
    no_variables.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    no_variables.setenv(layout.ROOT_ENV, str(tmp_path / "demos"))
    no_variables.setenv(human_demos.CACHE_ENV, str(tmp_path / "maps"))
    no_variables.setenv(cache.CACHE_ENV, str(tmp_path / "cache"))
    assert layout.default_root() == tmp_path / "demos"
    assert human_demos.default_cache_dir() == tmp_path / "maps"
    # $TORCHRL_SAEV_CACHE is a root: the checkpoints go to its pretrain/
    assert cache.default_cache_dir() == tmp_path / "cache" / "pretrain"
