"""Fetching a game's demonstrations from the public repository.

The repository serves raw files at ``<base_url>/<Game>NoFrameskip_v4/<path>``.
``demo.db`` comes first; the data files are then known from its rows and the
layout's naming scheme (:meth:`DemoRecord.relative_files`). Every file is
written to a temp file, checked against the server's ``Content-Length`` and
renamed into place, so an existing file is complete and is not fetched again
(delete ``demo.db`` to pick up episodes added upstream).
"""

from __future__ import annotations

import os
import urllib.error
import urllib.parse
import urllib.request
import warnings
from collections.abc import Iterable
from pathlib import Path

from tqdm.auto import tqdm

from torchrl_saev.checkpoint import atomic_write
from torchrl_saev.data.layout import (
    DEMO_DB,
    default_root,
    game_dirname,
    read_demo_db,
    select_records,
)
from torchrl_saev.envs.games import resolve_game

DEFAULT_URL = "https://raw.githubusercontent.com/gabrieledcjr/atari_human_demo/master"
_CHUNK = 1 << 16


class DownloadError(RuntimeError):
    """A file could not be fetched (offline, server error, short transfer); names the URL."""


class _NotOnServer(Exception):
    """HTTP 404: the repository does not hold the file."""


def fetch(url: str, dest: Path, *, progress: bool = True, timeout: float = 60.0) -> bool:
    """Downloads ``url`` atomically to ``dest``; False (no request) if ``dest`` exists.

    Raises:
        DownloadError: naming ``url``, when the server cannot be reached, answers
            with an error, or sends fewer or more bytes than its Content-Length.
    """
    if dest.is_file():
        return False
    try:
        response = urllib.request.urlopen(url, timeout=timeout)
    except urllib.error.HTTPError as err:
        if err.code == 404:
            raise _NotOnServer(url) from err
        raise DownloadError(f"cannot download {url}: HTTP {err.code} {err.reason}") from err
    except (urllib.error.URLError, OSError) as err:
        reason = getattr(err, "reason", err)
        raise DownloadError(f"cannot download {url} (offline?): {reason}") from err
    with response:
        header = response.headers.get("Content-Length")
        expected = int(header) if header is not None else None

        def write(f) -> None:
            received = 0
            with tqdm(
                total=expected,
                unit="B",
                unit_scale=True,
                desc=dest.name,
                disable=not progress,
                leave=False,
            ) as bar:
                try:
                    while chunk := response.read(_CHUNK):
                        f.write(chunk)
                        received += len(chunk)
                        bar.update(len(chunk))
                except OSError as err:
                    raise DownloadError(f"download of {url} broke off: {err}") from err
            if expected is not None and received != expected:
                raise DownloadError(
                    f"download of {url} got {received} bytes, Content-Length said {expected}"
                )

        atomic_write(dest, write)
    return True


def download_demos(
    game: str,
    root: str | os.PathLike | None = None,
    *,
    episodes: Iterable[int] | None = None,
    base_url: str = DEFAULT_URL,
    progress: bool = True,
) -> list[Path]:
    """Fetches ``demo.db`` and the data files of ``episodes`` (all for None) into ``root``.

    A data file the server does not have (HTTP 404) is warned about and left
    out, so the loader reports that episode as incomplete.

    Returns:
        The files fetched by this call (files already present are not).

    Raises:
        DownloadError: naming the URL that failed.
    """
    game = resolve_game(game)
    dirname = game_dirname(game)
    game_dir = (Path(root) if root is not None else default_root()) / dirname
    base = f"{base_url.rstrip('/')}/{dirname}"
    fetched = []
    db = game_dir / DEMO_DB
    try:
        if fetch(f"{base}/{DEMO_DB}", db, progress=progress):
            fetched.append(db)
    except _NotOnServer as err:
        raise DownloadError(f"cannot download {err}: HTTP 404, no such game folder") from None
    for record in select_records(read_demo_db(db, game), episodes, db):
        for relative in record.relative_files():
            url = f"{base}/{urllib.parse.quote(relative)}"
            try:
                if fetch(url, game_dir / relative, progress=progress):
                    fetched.append(game_dir / relative)
            except _NotOnServer:
                warnings.warn(
                    f"{url} is not on the server (HTTP 404): {game} demo id {record.id} "
                    f"({record.datetime}) stays incomplete",
                    stacklevel=2,
                )
    return fetched
