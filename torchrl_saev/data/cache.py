"""The memory-mapped cache of a decoded demonstration set.

Decoding means un-gzipping every images file, so it is done once: the rows go
to a :class:`~tensordict.TensorDict` memory-mapped under
``<cache_dir>/<Game>/<key>/``, beside ``demos.json`` (episode table and skipped
episodes). ``key`` hashes the format version, the selected ``demo.db`` rows and
the size and modification time of ``demo.db`` and of every data file they
name (or their absence), so a changed, added or removed file gives a new key:
the cache is never stale. A cache is built in a temp folder and renamed into
place, so a killed build leaves no half cache behind.

The cache is still checked before use, since a disk, a user or a sync tool can
damage it afterwards: ``demos.json`` keeps a manifest of every memory-mapped
entry (shape, dtype, byte size and a digest of a sample of its bytes, cheap even
for GBs of pixels) and a folder that does not match it, a missing entry or an
unreadable ``demos.json`` is rebuilt, with a warning naming it
(:func:`open_cache`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from tensordict import TensorDict

from torchrl_saev.data.layout import DemoRecord, EpisodeFiles

# bump when the rows written change meaning, so old caches are not read
FORMAT_VERSION = 1
_META = "demos.json"
# files up to this size are hashed whole; larger ones by _CHUNKS chunks of _CHUNK bytes
_WHOLE_FILE = 1 << 20
_CHUNK = 4096
_CHUNKS = 64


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


class CacheError(Exception):
    """A cache folder that does not match its manifest (the message names the folder)."""


def _sample_digest(path: Path, size: int) -> str:
    """sha256 of the whole file when small, else of evenly spaced chunks of it.

    Hashing all pixels on every load would cost seconds per GB; the sizes catch a
    truncation and the chunks an overwrite of any large part.
    """
    digest = hashlib.sha256()
    with path.open("rb") as f:
        if size <= _WHOLE_FILE:
            digest.update(f.read())
        else:
            for offset in range(0, size - _CHUNK + 1, (size - _CHUNK) // (_CHUNKS - 1)):
                f.seek(offset)
                digest.update(f.read(_CHUNK))
    return digest.hexdigest()[:32]


def _manifest(folder: Path, data: TensorDict) -> dict[str, dict]:
    entries = {}
    for key, tensor in data.items():
        path = folder / f"{key}.memmap"
        size = path.stat().st_size
        entries[key] = {
            "shape": list(tensor.shape),
            "dtype": str(tensor.dtype),
            "bytes": size,
            "sample": _sample_digest(path, size),
        }
    return entries


def _check_files(folder: Path, manifest: dict[str, dict]) -> None:
    for key, entry in manifest.items():
        path = folder / f"{key}.memmap"
        if not path.is_file():
            raise CacheError(f"{path} is missing")
        size = path.stat().st_size
        if size != entry["bytes"]:
            raise CacheError(f"{path} has {size} bytes, its manifest says {entry['bytes']}")
        if _sample_digest(path, size) != entry["sample"]:
            raise CacheError(f"{path} does not match its manifest's digest (overwritten?)")


def load_cached(folder: Path) -> CachedDemos | None:
    """The cache in ``folder``, or None when there is none.

    Raises:
        CacheError: the folder exists but its ``demos.json`` is unreadable or its
            entries do not match the manifest in it.
    """
    if not folder.exists():
        return None
    meta_path = folder / _META
    try:
        meta = json.loads(meta_path.read_text())
        # every field read below, so a foreign or older demos.json fails here, not later
        manifest = {
            str(key): {
                "shape": [int(n) for n in e["shape"]],
                "dtype": str(e["dtype"]),
                "bytes": int(e["bytes"]),
                "sample": str(e["sample"]),
            }
            for key, e in meta["manifest"].items()
        }
        episodes = [DemoEpisode(**e) for e in meta["episodes"]]
        skipped = [Skipped(**s) for s in meta["skipped"]]
    except FileNotFoundError:
        raise CacheError(f"{meta_path} is missing") from None
    except KeyError as err:
        raise CacheError(f"{meta_path} has no entry {err} (foreign or older file)") from None
    except (OSError, ValueError, TypeError, AttributeError) as err:
        # ValueError covers JSONDecodeError and bad UTF-8; TypeError/AttributeError a foreign file
        raise CacheError(f"{meta_path} is unreadable ({type(err).__name__}: {err})") from None
    _check_files(folder, manifest)
    try:
        data = TensorDict.load_memmap(folder)
    except Exception as err:  # tensordict raises many types for a damaged meta.json
        raise CacheError(
            f"{folder}: cannot load the memory map ({type(err).__name__}: {err})"
        ) from None
    states = sum(e.states for e in episodes)
    for key, entry in manifest.items():
        tensor = data.get(key, None)
        found = None if tensor is None else (list(tensor.shape), str(tensor.dtype))
        if found != (entry["shape"], entry["dtype"]) or entry["shape"][0] != states:
            raise CacheError(
                f"{folder}: entry {key!r} is {found}, its manifest says "
                f"{(entry['shape'], entry['dtype'])} for {states} states"
            )
    if set(data.keys()) != set(manifest):
        raise CacheError(f"{folder}: entries {sorted(data.keys())} differ from the manifest's")
    return CachedDemos(data=data, episodes=episodes, skipped=skipped)


def _discard(folder: Path) -> None:
    """Moves ``folder`` aside (atomic, so a concurrent build can publish) and deletes it."""
    aside = Path(tempfile.mkdtemp(prefix=f".{folder.name}.bad.", dir=folder.parent))
    try:
        os.rename(folder, aside / folder.name)
    except FileNotFoundError:  # another process discarded it first
        pass
    shutil.rmtree(aside, ignore_errors=True)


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
            "manifest": _manifest(tmp, TensorDict.load_memmap(tmp)),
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


def open_cache(folder: Path, write: Writer) -> CachedDemos:
    """The cache in ``folder``, built by ``write`` (see :func:`build_cache`) when there is
    none, and rebuilt with a warning naming what is wrong when it fails its checks."""
    try:
        cached = load_cached(folder)
    except CacheError as err:
        warnings.warn(f"demonstration cache damaged: {err}; rebuilding {folder}", stacklevel=3)
        _discard(folder)
        cached = None
    return cached if cached is not None else build_cache(folder, write)
