"""The pinned demonstrations: which files, of what size and content, at which commit.

``demo_manifest.json`` (written by ``tools/make_demo_manifest.py``) lists every file
:func:`~torchrl_saev.data.download_demos` fetches for the games it covers, with its size
and git blob SHA-1 at one commit of github.com/gabrieledcjr/atari_human_demo. Git's own
digest, ``sha1(b"blob <size>\\0" + content)``, rather than a plain hash, so that the
manifest can be checked against the repository without downloading it (``git ls-tree
-l``). A file's digest is remembered by its size and modification time, so checking a root
again does not read its 50 MB again: in ``<game dir>/.verified.json`` where the library
downloads (it writes there anyway), for the process elsewhere, since a root read with
``download=False`` may be a shared copy or a user's recordings that nothing should write to.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from torchrl_saev.artefacts.checkpoint import atomic_write
from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.data.layout import DEMO_DB, default_root, game_dirname, game_folder
from torchrl_saev.envs.games import resolve_game

log = logging.getLogger("torchrl_saev.data")

MANIFEST_PATH = Path(__file__).with_name("demo_manifest.json")
MEMO_NAME = ".verified.json"
_CHUNK = 1 << 20


@dataclass(frozen=True)
class PinnedFile:
    """One file of the manifest: ``path`` relative to the demonstrations root, ``size``
    in bytes (None where the manifest's source did not know it) and git blob ``sha1``."""

    path: str
    size: int | None
    sha1: str


@dataclass(frozen=True)
class Manifest:
    """The pinned ``commit``, the ``base_url`` serving its files, and the files."""

    commit: str
    base_url: str
    files: tuple[PinnedFile, ...]

    def game_files(self, game: str) -> dict[str, PinnedFile]:
        """``game``'s files by their path relative to its folder (``demo.db``, ``data/...``);
        empty for a game the manifest does not cover."""
        prefix = f"{game_dirname(game)}/"
        return {f.path.removeprefix(prefix): f for f in self.files if f.path.startswith(prefix)}

    def games(self) -> list[str]:
        """The games covered (those with a ``demo.db``), alphabetically."""
        suffix = f"NoFrameskip_v4/{DEMO_DB}"
        return sorted(f.path.removesuffix(suffix) for f in self.files if f.path.endswith(suffix))


def read_manifest(path: str | os.PathLike) -> Manifest:
    """The manifest in ``path`` (the JSON ``tools/make_demo_manifest.py`` writes)."""
    data = json.loads(Path(path).read_text())
    files = tuple(PinnedFile(f["path"], f["size"], f["sha1"]) for f in data["files"])
    return Manifest(data["commit"], data["base_url"], files)


@functools.cache
def pinned_manifest() -> Manifest:
    """The manifest shipped with the package."""
    return read_manifest(MANIFEST_PATH)


def blob_sha1(path: str | os.PathLike) -> str:
    """Git's blob SHA-1 of the file at ``path``, read in chunks."""
    with open(path, "rb") as f:
        digest = hashlib.sha1(f"blob {os.fstat(f.fileno()).st_size}\0".encode())
        while chunk := f.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


# digests of the game folders this process checked, by resolved folder
_IN_PROCESS: dict[Path, dict[str, list]] = {}


class DigestMemo:
    """The digests of a game folder's files, each valid while the file keeps the size and
    modification time it had when hashed. Read from ``<game dir>/.verified.json`` and this
    process's earlier checks; :meth:`save` writes the file only with ``persist``."""

    def __init__(self, game_dir: Path, *, persist: bool = False) -> None:
        self.game_dir = game_dir
        self.path = game_dir / MEMO_NAME
        self.persist = persist
        self._key = game_dir.resolve()
        self._entries = _read_memo(self.path)
        self._entries.update(_IN_PROCESS.get(self._key, {}))
        self._changed = False

    def digest(self, path: Path) -> str:
        """``path``'s git blob SHA-1, hashed only when the memo has none for its size and
        modification time."""
        stat = path.stat()
        key = path.relative_to(self.game_dir).as_posix()
        entry = self._entries.get(key)
        if entry is not None and entry[:2] == [stat.st_size, stat.st_mtime_ns]:
            return entry[2]
        sha1 = blob_sha1(path)
        self.remember(path, sha1)
        return sha1

    def remember(self, path: Path, sha1: str) -> None:
        """Records ``sha1`` as the digest of ``path`` as it is now."""
        stat = path.stat()
        key = path.relative_to(self.game_dir).as_posix()
        self._entries[key] = [stat.st_size, stat.st_mtime_ns, sha1]
        self._changed = True

    def save(self) -> None:
        """Keeps the digests for this process and, with ``persist``, writes the memo file
        if they changed (a folder that cannot be written only costs hashing next time)."""
        _IN_PROCESS[self._key] = dict(self._entries)
        if not (self.persist and self._changed):
            return
        text = json.dumps({"format": 1, "files": self._entries}, indent=1, sort_keys=True)
        try:
            atomic_write(self.path, lambda f: f.write(text.encode()))
        except OSError as err:
            log.debug("cannot write %s (%s); the digests are kept for this process", self.path, err)
        self._changed = False


def _read_memo(path: Path) -> dict[str, list]:
    """The entries of a memo file; none when it is missing or unreadable (then every file
    is hashed again, which is only slower)."""
    try:
        data = json.loads(path.read_text())
        files = data["files"]
        return {
            str(k): list(v)
            for k, v in files.items()
            if isinstance(v, list) and len(v) == 3 and isinstance(v[2], str)
        }
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return {}


def check_file(path: Path, pinned: PinnedFile, memo: DigestMemo) -> str | None:
    """What is wrong with ``path`` as the manifest's ``pinned`` file, as one line naming
    it (``missing``, ``wrong size``, ``wrong digest`` with the expected and actual
    digest); None when it matches."""
    if not path.is_file():
        return f"{path}: missing"
    actual = memo.digest(path)
    size = path.stat().st_size
    if pinned.size is not None and size != pinned.size:
        return (
            f"{path}: wrong size: {size:,} bytes, expected {pinned.size:,} "
            f"(git blob SHA-1 {actual}, expected {pinned.sha1})"
        )
    if actual != pinned.sha1:
        return f"{path}: wrong digest: git blob SHA-1 {actual}, expected {pinned.sha1}"
    return None


def check_files(
    game_dir: Path,
    pinned: dict[str, PinnedFile],
    relative: Iterable[str],
    *,
    missing_ok: bool = False,
) -> list[str]:
    """One line per file of ``relative`` (paths in ``game_dir``) that ``pinned`` lists and
    that does not match it; ``missing_ok`` passes files that are not on disk."""
    memo = DigestMemo(game_dir)
    problems = []
    try:
        for rel in relative:
            if rel not in pinned or (missing_ok and not (game_dir / rel).is_file()):
                continue
            problem = check_file(game_dir / rel, pinned[rel], memo)
            if problem is not None:
                problems.append(problem)
    finally:
        memo.save()
    return problems


def verify_demos(
    game: str,
    root: str | os.PathLike | None = None,
    *,
    manifest: Manifest | None = None,
) -> list[str]:
    """Checks every pinned file of ``game`` under ``root`` (default
    :func:`~torchrl_saev.data.default_root`) against the manifest.

    Returns:
        One line per missing, wrong-size or wrong-digest file, naming it; empty when all
        match.

    Raises:
        DemoDataError: the manifest does not cover ``game``.
    """
    game = resolve_game(game)
    manifest = manifest or pinned_manifest()
    pinned = manifest.game_files(game)
    if not pinned:
        raise DemoDataError(
            f"the demonstrations manifest pins no {game} files; it covers "
            f"{', '.join(manifest.games())}"
        )
    game_dir = game_folder(root if root is not None else default_root(), game)
    return check_files(game_dir, pinned, sorted(pinned))


def require_pinned(
    game: str, game_dir: Path, relative: Iterable[str], *, manifest: Manifest | None = None
) -> None:
    """Raises if a file of ``relative`` (in ``game_dir``) that the manifest pins and that is
    on disk differs from it; files not on disk are left to the loader to report.

    Raises:
        DemoDataError: listing every such file with its expected and actual digest.
    """
    manifest = manifest or pinned_manifest()
    problems = check_files(game_dir, manifest.game_files(game), relative, missing_ok=True)
    if problems:
        raise DemoDataError(
            f"{game_dir}: {len(problems)} file(s) differ from the pinned demonstrations "
            f"(commit {manifest.commit[:7]}): {'; '.join(problems)}. Delete them and download "
            "again (demos.download=true), or pass verify=False (demos.verify=false) for "
            "your own recordings"
        )
