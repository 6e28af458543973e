"""The memory-mapped cache of a decoded demonstration set.

Decoding means un-gzipping every images file, so it is done once: the rows go
to a :class:`~tensordict.TensorDict` memory-mapped under
``<cache_dir>/<Game>/<key>/``, beside ``demos.json`` (episode table and skipped
episodes). ``key`` hashes the format version, the selected ``demo.db`` rows and
the size and modification time of ``demo.db`` and of every data file they
name (or their absence), so a changed, added or removed file gives a new key:
the cache is never stale. A cache is built in a temp folder and renamed into
place, so a killed build leaves no half cache behind.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from tensordict import TensorDict

from torchrl_saev.data.layout import DemoRecord, EpisodeFiles

# bump when the rows written change meaning, so old caches are not read
FORMAT_VERSION = 1
_META = "demos.json"


@dataclass(frozen=True)
class DemoEpisode:
    """One loaded episode: its ``demo.db`` facts and its rows ``start:start + states``."""

    id: int
    score: float
    states: int
    duration: str
    datetime: str
    host: str
    start: int


@dataclass(frozen=True)
class Skipped:
    """An episode left out, and why (the :class:`DemoDataError` message)."""

    id: int
    datetime: str
    reason: str


@dataclass(frozen=True)
class CachedDemos:
    data: TensorDict
    episodes: list[DemoEpisode]
    skipped: list[Skipped]


def _stamp(path: Path) -> list[int] | None:
    try:
        stat = path.stat()
    except FileNotFoundError:
        return None
    return [stat.st_size, stat.st_mtime_ns]


def cache_key(game: str, db: Path, selected: Sequence[tuple[DemoRecord, EpisodeFiles]]) -> str:
    """Hash of everything the decoded rows depend on."""
    content = {
        "version": FORMAT_VERSION,
        "game": game,
        "db": _stamp(db),
        "episodes": [
            [
                dataclasses.asdict(record),
                files.folder.is_dir(),
                _stamp(files.pkl),
                _stamp(files.images),
            ]
            for record, files in selected
        ],
    }
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:20]


def load_cached(folder: Path) -> CachedDemos | None:
    """The cache in ``folder``, or None when there is none."""
    meta_path = folder / _META
    if not meta_path.is_file():
        return None
    meta = json.loads(meta_path.read_text())
    return CachedDemos(
        data=TensorDict.load_memmap(folder),
        episodes=[DemoEpisode(**e) for e in meta["episodes"]],
        skipped=[Skipped(**s) for s in meta["skipped"]],
    )


Writer = Callable[[Path], tuple[list[DemoEpisode], list[Skipped]]]


def build_cache(folder: Path, write: Writer) -> CachedDemos:
    """Runs ``write(temp_folder)`` then renames the temp folder to ``folder``.

    ``write`` memory-maps the rows into the temp folder and returns the
    episodes it wrote and those it skipped; this adds ``demos.json`` and
    publishes the folder. If another process published the same key first,
    its (identical) cache is used.
    """
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        episodes, skipped = write(tmp)
        meta = {
            "episodes": [dataclasses.asdict(e) for e in episodes],
            "skipped": [dataclasses.asdict(s) for s in skipped],
        }
        (tmp / _META).write_text(json.dumps(meta, indent=1))
        try:
            os.rename(tmp, folder)
        except OSError:
            if not (folder / _META).is_file():
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return load_cached(folder)
