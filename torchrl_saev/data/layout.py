"""Where the human demonstrations live on disk, and what ``demo.db`` says about them.

The layout is the one of github.com/gabrieledcjr/atari_human_demo, per game::

    <root>/<Game>NoFrameskip_v4/demo.db      SQLite, table demo_samples: one row per episode
    <root>/<Game>NoFrameskip_v4/data/<hostname>/<datetime_collected>/<Game>NoFrameskip-v4.pkl
    <root>/<Game>NoFrameskip_v4/data/<hostname>/<datetime_collected>/<Game>NoFrameskip-v4-images.h5.gz

so the data files of a row are known from the row alone.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.envs.games import gym_id, resolve_game
from torchrl_saev.settings.user_cache import user_cache_root

DEMO_DB = "demo.db"
#: Environment variable naming the demonstrations root.
ROOT_ENV = "TORCHRL_SAEV_DATA"


def default_root() -> Path:
    """``$TORCHRL_SAEV_DATA``, else ``atari_human_demo`` under :func:`user_cache_root`."""
    env = os.environ.get(ROOT_ENV)
    if env:
        return Path(env).expanduser()
    return user_cache_root() / "atari_human_demo"


def game_dirname(game: str) -> str:
    """The game's folder name, e.g. ``"MsPacmanNoFrameskip_v4"``."""
    return gym_id(game).replace("-", "_")


def game_folder(root: str | os.PathLike, game: str) -> Path:
    """``<root>/<Game>NoFrameskip_v4``."""
    return Path(root).expanduser() / game_dirname(game)


@dataclass(frozen=True)
class DemoRecord:
    """One row of ``demo.db``: an episode played by a human.

    ``score`` is the episode's total reward, ``states`` the number of stored
    states (``memory_size``), ``datetime`` the data sub-folder name.
    """

    id: int
    datetime: str
    host: str
    env_id: str
    score: float
    states: int
    duration: str

    def relative_folder(self) -> str:
        """The data folder relative to the game folder: ``data/<host>/<datetime>``."""
        return f"data/{self.host}/{self.datetime}"

    def relative_files(self) -> tuple[str, str]:
        """``(pkl, images)`` paths relative to the game folder."""
        folder = self.relative_folder()
        return f"{folder}/{self.env_id}.pkl", f"{folder}/{self.env_id}-images.h5.gz"


@dataclass(frozen=True)
class EpisodeFiles:
    """The data files of one ``demo.db`` row."""

    folder: Path
    pkl: Path
    images: Path


def episode_files(game_dir: Path, record: DemoRecord) -> EpisodeFiles:
    """Paths of ``record``'s data files under ``game_dir``."""
    pkl, images = record.relative_files()
    return EpisodeFiles(game_dir / record.relative_folder(), game_dir / pkl, game_dir / images)


_COLUMNS = "id, datetime_collected, hostname, env_id, total_reward, memory_size, duration"


def read_demo_db(path: str | os.PathLike, game: str | None = None) -> list[DemoRecord]:
    """Rows of ``demo_samples`` in ``path``, by id.

    Raises:
        DemoDataError: the file is missing, not SQLite, lacks the table, or (with
            ``game``) lists an episode of another game.
    """
    path = Path(path)
    if not path.is_file():
        raise DemoDataError(
            f"{path}: file missing; point demos.root (root=) at a copy of the demonstrations "
            "or download them (demos.download=true, download=True)"
        )
    try:
        # read-only URI: opening must never create or modify the database
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            rows = con.execute(f"SELECT {_COLUMNS} FROM demo_samples ORDER BY id").fetchall()
        finally:
            con.close()
    except sqlite3.Error as err:
        raise DemoDataError(f"{path}: cannot read table demo_samples ({err})") from err
    records = [
        DemoRecord(int(i), str(dt), str(host), str(env), float(score), int(size), str(duration))
        for i, dt, host, env, score, size, duration in rows
    ]
    if game is not None:
        expected = gym_id(resolve_game(game))
        for record in records:
            if record.env_id != expected:
                raise DemoDataError(
                    f"{path}: id {record.id} is an episode of {record.env_id}, expected {expected}"
                )
    return records


def select_records(
    records: list[DemoRecord], episodes: Iterable[int] | None, db: Path
) -> list[DemoRecord]:
    """The rows with ids in ``episodes`` (all rows for None), by id.

    Raises:
        DemoDataError: an id that ``db`` does not list.
    """
    if episodes is None:
        return records
    by_id = {r.id: r for r in records}
    wanted = sorted({int(i) for i in episodes})
    unknown = [i for i in wanted if i not in by_id]
    if unknown:
        raise DemoDataError(f"{db}: no episode with id {unknown}; it lists ids {sorted(by_id)}")
    return [by_id[i] for i in wanted]
