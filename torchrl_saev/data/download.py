"""Fetching a game's demonstrations from the public repository, at its pinned commit.

The repository serves raw files at ``<base_url>/<Game>NoFrameskip_v4/<path>``; the
default ``base_url`` is the commit the manifest pins (:mod:`torchrl_saev.data.manifest`),
not a branch, so the files cannot change under a user. ``demo.db`` comes first; the data
files are then known from its rows and the layout's naming scheme
(:meth:`DemoRecord.relative_files`). Every file is written to ``<file>.part``, checked
(the server's ``Content-Length``, then the manifest's size and git blob SHA-1) and renamed
into place. A transfer that breaks off keeps its ``.part``, and the next call resumes it
with an HTTP Range request (or starts that file again if the server ignores Range). A
file already on disk is checked against the manifest once and remembered by its size and
modification time (``.verified.json``), so a complete root is neither fetched nor read
again (delete ``demo.db`` to pick up episodes added upstream).
"""

from __future__ import annotations

import contextlib
import fcntl
import http.client
import logging
import os
import urllib.error
import urllib.parse
import urllib.request
import warnings
from collections.abc import Iterable, Iterator
from pathlib import Path

from tqdm.auto import tqdm

from torchrl_saev.data.layout import (
    DEMO_DB,
    default_root,
    game_dirname,
    read_demo_db,
    select_records,
)
from torchrl_saev.data.manifest import (
    DigestMemo,
    Manifest,
    PinnedFile,
    blob_sha1,
    check_file,
    pinned_manifest,
)
from torchrl_saev.envs.games import resolve_game

log = logging.getLogger("torchrl_saev.data")

DEFAULT_URL = pinned_manifest().base_url
_CHUNK = 1 << 16
_LOCK_NAME = ".download.lock"


class DownloadError(RuntimeError):
    """A file could not be fetched (offline, server error, short transfer) or does not
    match the manifest; names the URL or the file."""


class _NotOnServer(Exception):
    """HTTP 404: the repository does not hold the file."""


def part_path(dest: Path) -> Path:
    """Where ``dest`` is downloaded to before it is checked: ``<dest>.part``."""
    return dest.with_name(dest.name + ".part")


def fetch(
    url: str,
    dest: Path,
    *,
    pinned: PinnedFile | None = None,
    memo: DigestMemo | None = None,
    progress: bool = True,
    timeout: float = 60.0,
) -> bool:
    """Downloads ``url`` to ``dest`` through ``<dest>.part``; False (no request) if ``dest``
    exists. A ``.part`` left by a broken transfer is resumed.

    With ``pinned``, the file must have its size (when known) and git blob SHA-1 before
    it is renamed to ``dest``; ``memo`` then remembers the digest.

    Raises:
        DownloadError: naming ``url``, when the server cannot be reached, answers with an
            error or breaks off (the ``.part`` is kept for the next call), or naming the
            file with the expected and actual digest when it does not match ``pinned``
            (the ``.part`` is deleted).
    """
    if dest.is_file():
        return False
    part = part_path(dest)
    offset = part.stat().st_size if part.is_file() else 0
    size = pinned.size if pinned is not None else None
    # a complete .part (a process killed before its rename) needs no request, only the check
    if size is None or offset != size:
        if size is not None and offset > size:
            part.unlink()
            offset = 0
        response, offset = _request(url, offset, timeout)
        with response:
            _receive(response, url, part, offset, progress)
    _place(url, part, dest, pinned, memo)
    return True


def _request(url: str, offset: int, timeout: float) -> tuple[http.client.HTTPResponse, int]:
    """The response for ``url`` from byte ``offset`` on, and the offset it starts at: 0
    when the server sent the whole file (it ignored the Range header)."""
    headers = {"Range": f"bytes={offset}-"} if offset else {}
    try:
        request = urllib.request.Request(url, headers=headers)
        response = urllib.request.urlopen(request, timeout=timeout)
    except urllib.error.HTTPError as err:
        if err.code == 404:
            raise _NotOnServer(url) from err
        if err.code == 416 and offset:  # the .part is not a prefix of the file: start again
            return _request(url, 0, timeout)
        raise DownloadError(f"cannot download {url}: HTTP {err.code} {err.reason}") from err
    except (urllib.error.URLError, OSError) as err:
        reason = getattr(err, "reason", err)
        raise DownloadError(f"cannot download {url} (offline?): {reason}") from err
    if response.status != 206:
        return response, 0
    if offset and response.headers.get("Content-Range", "").startswith(f"bytes {offset}-"):
        return response, offset
    response.close()  # a part of the file, but not the one asked for
    if not offset:
        raise DownloadError(f"cannot download {url}: HTTP 206 to a request for the whole file")
    return _request(url, 0, timeout)


def _receive(response, url: str, part: Path, offset: int, progress: bool) -> None:
    """Appends the body of ``response`` to ``part`` at ``offset``, checking its length."""
    header = response.headers.get("Content-Length")
    expected = int(header) if header is not None else None
    received = 0
    part.parent.mkdir(parents=True, exist_ok=True)
    with (
        open(part, "r+b" if offset else "wb") as f,
        tqdm(
            total=None if expected is None else offset + expected,
            initial=offset,
            unit="B",
            unit_scale=True,
            desc=part.name.removesuffix(".part"),
            disable=not progress,
            leave=False,
        ) as bar,
    ):
        f.seek(offset)
        f.truncate()
        try:
            while chunk := response.read(_CHUNK):
                f.write(chunk)
                received += len(chunk)
                bar.update(len(chunk))
        except (OSError, http.client.HTTPException) as err:
            raise DownloadError(
                f"download of {url} broke off after {offset + received:,} bytes ({err}); "
                f"they are kept in {part} and the next download resumes from there"
            ) from err
        finally:
            f.flush()
            os.fsync(f.fileno())
    if expected is not None and received != expected:
        raise DownloadError(
            f"download of {url} got {received} bytes, Content-Length said {expected}; "
            f"{offset + received:,} bytes are kept in {part} and the next download resumes"
        )


def _place(url: str, part: Path, dest: Path, pinned: PinnedFile | None, memo) -> None:
    """Renames a complete ``part`` to ``dest`` if it matches ``pinned``, else deletes it."""
    if pinned is not None:
        sha1 = blob_sha1(part)
        size = part.stat().st_size
        if sha1 != pinned.sha1 or (pinned.size is not None and size != pinned.size):
            part.unlink()
            expected = "" if pinned.size is None else f" ({pinned.size:,} bytes)"
            raise DownloadError(
                f"download of {url} does not match the pinned manifest: {dest}: git blob "
                f"SHA-1 {sha1} ({size:,} bytes), expected {pinned.sha1}{expected}; "
                "the download was deleted"
            )
    os.replace(part, dest)
    if pinned is not None and memo is not None:
        memo.remember(dest, sha1)


def _same_file(f, path: Path) -> bool:
    try:
        return os.fstat(f.fileno()).st_ino == path.stat().st_ino
    except FileNotFoundError:
        return False


@contextlib.contextmanager
def _exclusive(game_dir: Path) -> Iterator[None]:
    """Holds a POSIX lock on ``<game dir>/.download.lock`` for the block, so that jobs
    sharing a root (a sweep) never write the same ``.part`` at once: a second job waits,
    then finds the files in place. The lock file is removed while still locked (a waiter
    then sees that its file is gone and locks the next one), and a game folder this call
    created is removed again if nothing was written to it."""
    created = not game_dir.exists()
    game_dir.mkdir(parents=True, exist_ok=True)
    path = game_dir / _LOCK_NAME
    while True:
        lock = open(path, "a+b")
        try:
            fcntl.lockf(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            log.info("another process is downloading into %s; waiting for it", game_dir)
            fcntl.lockf(lock, fcntl.LOCK_EX)
        if _same_file(lock, path):
            break
        lock.close()
    try:
        yield
    finally:
        path.unlink(missing_ok=True)
        lock.close()
        if created:
            with contextlib.suppress(OSError):
                game_dir.rmdir()


def _ensure(
    url: str,
    dest: Path,
    pinned: PinnedFile | None,
    memo: DigestMemo,
    *,
    verify: bool,
    progress: bool,
) -> bool:
    """Fetches ``dest`` unless it is on disk; True if fetched. A file on disk is checked
    against ``pinned`` (with ``verify``), through ``memo``.

    Raises:
        DownloadError: the file on disk does not match ``pinned``, or as :func:`fetch`.
    """
    if dest.is_file():
        problem = check_file(dest, pinned, memo) if verify and pinned is not None else None
        if problem is not None:
            raise DownloadError(
                f"{problem} ; it differs from the pinned file: delete it to download it again"
            )
        return False
    return fetch(url, dest, pinned=pinned, memo=memo, progress=progress)


def download_demos(
    game: str,
    root: str | os.PathLike | None = None,
    *,
    episodes: Iterable[int] | None = None,
    base_url: str = DEFAULT_URL,
    progress: bool = True,
    verify: bool = True,
    manifest: Manifest | None = None,
) -> list[Path]:
    """Fetches ``demo.db`` and the data files of ``episodes`` (all for None) into ``root``.

    Downloads are checked against ``manifest`` (default: the pinned one); with
    ``verify``, so are the files already on disk (once: see
    :class:`~torchrl_saev.data.manifest.DigestMemo`). A data file the server does not
    have (HTTP 404) is warned about and left out, so the loader reports that episode as
    incomplete.

    Returns:
        The files fetched by this call (files already present are not).

    Raises:
        DownloadError: naming the URL that failed, or the file that does not match the
            manifest with its expected and actual digest.
    """
    game = resolve_game(game)
    dirname = game_dirname(game)
    game_dir = (Path(root) if root is not None else default_root()) / dirname
    base = f"{base_url.rstrip('/')}/{dirname}"
    pinned = (manifest or pinned_manifest()).game_files(game)
    if not pinned:
        warnings.warn(
            f"the demonstrations manifest pins no {game} files: they are checked against "
            "their Content-Length only",
            stacklevel=2,
        )
    with _exclusive(game_dir):
        memo = DigestMemo(game_dir, persist=True)
        try:
            return _download(game, game_dir, base, episodes, pinned, memo, verify, progress)
        finally:
            memo.save()


def _download(game, game_dir, base, episodes, pinned, memo, verify, progress) -> list[Path]:
    fetched = []
    db = game_dir / DEMO_DB
    try:
        url = f"{base}/{DEMO_DB}"
        if _ensure(url, db, pinned.get(DEMO_DB), memo, verify=verify, progress=progress):
            fetched.append(db)
    except _NotOnServer as err:
        raise DownloadError(f"cannot download {err}: HTTP 404, no such game folder") from None
    for record in select_records(read_demo_db(db, game), episodes, db):
        for relative in record.relative_files():
            url = f"{base}/{urllib.parse.quote(relative)}"
            dest = game_dir / relative
            try:
                if _ensure(url, dest, pinned.get(relative), memo, verify=verify, progress=progress):
                    fetched.append(dest)
            except _NotOnServer:
                warnings.warn(
                    f"{url} is not on the server (HTTP 404): {game} demo id {record.id} "
                    f"({record.datetime}) stays incomplete",
                    stacklevel=3,
                )
    return fetched
