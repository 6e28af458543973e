"""Writing recorded episodes in the public demonstrations' layout.

Per game, under ``root``::

    <Game>NoFrameskip_v4/demo.db                      one row per episode (table demo_samples)
    <Game>NoFrameskip_v4/data/<host>/<datetime>/<Game>NoFrameskip-v4.pkl
    <Game>NoFrameskip_v4/data/<host>/<datetime>/<Game>NoFrameskip-v4-images.h5.gz
    <Game>NoFrameskip_v4/log/<host>/<session datetime>.log

The ``.pkl`` has the same keys, key order, dtypes and pickle protocol as the
public files. One difference: ``full_state`` holds ALE 0.12's serialized
``cloneState()`` (7,725 bytes for MsPacman), not the 1,021-byte states of the
ALE the public data was recorded with; those cannot be restored by today's
ALE anyway, and truncating ours to 1,021 would make them unrestorable too.
``full_state_size`` says the width; ``ale_py.ALEState(row.tobytes())`` restores.

The images file is HDF5 with PyTables' attributes, as the public files are, so
PyTables and h5py both read it. The data files are written to a temp file and
renamed; the ``demo.db`` row is inserted last, in one SQLite transaction, so a
row never points at files that are not all there. (The database itself is not
replaced by rename: that would drop a row another recorder committed meanwhile.)
"""

from __future__ import annotations

import datetime as dt
import gzip
import io
import os
import pickle
import sqlite3
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from torchrl_saev.artefacts.checkpoint import atomic_write
from torchrl_saev.data.layout import game_folder
from torchrl_saev.envs.games import gym_id, resolve_game
from torchrl_saev.recording.states import FRAMES_PER_STATE, RecordedEpisode

# The public demo.db's schema, verbatim (sqlite_master keeps the text as written).
DEMO_TABLE_SQL = """CREATE TABLE demo_samples
               (id INTEGER PRIMARY KEY AUTOINCREMENT,
                datetime_collected TEXT,
                env_id TEXT,
                episodic_life INTEGER,
                frameskip INTEGER,
                total_reward REAL,
                memory_size INTEGER,
                start_time TIMESTAMP,
                end_time TIMESTAMP,
                duration TEXT,
                time_limit TEXT,
                total_steps INTEGER,
                log_file TEXT,
                hostname TEXT,
                demo_speed_hz REAL)"""

DATETIME_FORMAT = "%Y%m%d_%H%M%S"
#: Readers pair a state with the action stored one row later, so one state is no demonstration.
MIN_STATES = 2

# PyTables' bookkeeping attributes, as found in the public images files.
_ROOT_ATTRS = {
    "CLASS": np.bytes_(b"GROUP"),
    "PYTABLES_FORMAT_VERSION": np.bytes_(b"2.1"),
    "TITLE": np.bytes_(b"Images Array"),
    "VERSION": np.bytes_(b"1.0"),
}
_IMAGES_ATTRS = {
    "CLASS": np.bytes_(b"ARRAY"),
    "FLAVOR": np.bytes_(b"numpy"),
    "TITLE": h5py.Empty("S1"),
    "VERSION": np.bytes_(b"2.4"),
}


@dataclass(frozen=True)
class WrittenEpisode:
    """Where an episode went: its ``demo.db`` id and its two data files."""

    id: int
    datetime_collected: str
    pkl: Path
    images: Path
    size: int
    total_reward: float


def time_limit_text(minutes: float) -> str:
    """``"00:20:00"`` for 20 minutes, the public ``time_limit`` column's format."""
    seconds = round(minutes * 60)
    return f"{seconds // 3600:02d}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def _timestamp(t: dt.datetime) -> str:
    return t.isoformat(sep=" ", timespec="microseconds")


class DemoWriter:
    """Appends recorded episodes to ``root`` in the public demonstrations' layout.

    Args:
        root: folder holding one ``<Game>NoFrameskip_v4`` folder per game.
        game: any name :func:`~torchrl_saev.envs.games.resolve_game` accepts.
        host: the ``data/<host>`` and ``log/<host>`` folder and ``hostname`` column.
        fps: emulator frames per second of play (``demo_speed_hz``).
        time_limit_minutes: the per-episode limit (``time_limit``).
    """

    def __init__(
        self,
        root: str | os.PathLike,
        game: str,
        host: str,
        *,
        fps: float = 60.0,
        time_limit_minutes: float = 20.0,
    ) -> None:
        if not host or os.sep in host:
            raise ValueError(f"host must be a non-empty folder name, got {host!r}")
        self.game = resolve_game(game)
        self.env_id = gym_id(self.game)
        self.folder = game_folder(root, self.game)
        self.host = host
        self.fps = float(fps)
        self.time_limit = time_limit_text(time_limit_minutes)

    @property
    def db_path(self) -> Path:
        return self.folder / "demo.db"

    def log_path(self, session_start: dt.datetime) -> Path:
        """``log/<host>/<datetime>.log`` for a recording session started at ``session_start``."""
        return self.folder / "log" / self.host / f"{session_start.strftime(DATETIME_FORMAT)}.log"

    def write(self, episode: RecordedEpisode, *, log_file: str) -> WrittenEpisode:
        """Writes ``episode``'s files and appends its ``demo.db`` row (the next id)."""
        if episode.size < MIN_STATES:
            raise ValueError(
                f"episode has {episode.size} states, need at least {MIN_STATES}: a state's "
                "action is read from the next one"
            )
        stamp, folder = self._new_episode_folder(episode.start_time)
        images = folder / f"{self.env_id}-images.h5.gz"
        pkl = folder / f"{self.env_id}.pkl"
        atomic_write(images, lambda f: f.write(_images_h5_gz(episode.images, images.name[:-3])))
        atomic_write(pkl, lambda f: pickle.dump(_memory_dict(episode), f, protocol=4))
        episode_id = self._insert_row(episode, stamp, log_file)
        return WrittenEpisode(episode_id, stamp, pkl, images, episode.size, episode.total_reward)

    def _new_episode_folder(self, start: dt.datetime) -> tuple[str, Path]:
        # The folder name is the episode's key in demo.db and has one-second
        # resolution; an episode started within the same second as another
        # (only scripted ones are that short) takes the next free second.
        data = self.folder / "data" / self.host
        while (data / start.strftime(DATETIME_FORMAT)).exists():
            start += dt.timedelta(seconds=1)
        stamp = start.strftime(DATETIME_FORMAT)
        (data / stamp).mkdir(parents=True)
        return stamp, data / stamp

    def _insert_row(self, episode: RecordedEpisode, stamp: str, log_file: str) -> int:
        self.folder.mkdir(parents=True, exist_ok=True)
        con = sqlite3.connect(self.db_path)
        try:
            with con:
                con.execute(DEMO_TABLE_SQL.replace("CREATE TABLE", "CREATE TABLE IF NOT EXISTS", 1))
                cursor = con.execute(
                    "INSERT INTO demo_samples (datetime_collected, env_id, episodic_life,"
                    " frameskip, total_reward, memory_size, start_time, end_time, duration,"
                    " time_limit, total_steps, log_file, hostname, demo_speed_hz)"
                    " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        stamp,
                        self.env_id,
                        1,
                        FRAMES_PER_STATE,
                        episode.total_reward,
                        episode.size,
                        _timestamp(episode.start_time),
                        _timestamp(episode.end_time),
                        str(episode.end_time - episode.start_time),
                        self.time_limit,
                        episode.total_steps,
                        log_file,
                        self.host,
                        self.fps,
                    ),
                )
            return int(cursor.lastrowid)
        finally:
            con.close()


def _memory_dict(episode: RecordedEpisode) -> dict:
    # Same keys in the same order as the public files' replay-memory dump.
    return {
        "num_actions": episode.num_actions,
        "bottom": 0,
        "full_state_size": episode.full_state.shape[1],
        "rewards": episode.rewards,
        "top": 0,
        "phi_length": FRAMES_PER_STATE,
        "actions": episode.actions,
        "size": episode.size,
        "height": episode.images.shape[1],
        "lives": episode.lives,
        "width": episode.images.shape[2],
        "max_steps": episode.size,
        "full_state": episode.full_state,
        "imgs_normalized": False,
        "terminal": episode.terminal,
        "wrap_memory": False,
    }


def _images_h5_gz(images: np.ndarray, inner_name: str) -> bytes:
    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as h5:
        h5.attrs.update(_ROOT_ATTRS)
        dataset = h5.create_dataset("images", data=images)
        dataset.attrs.update(_IMAGES_ATTRS)
    out = io.BytesIO()
    with gzip.GzipFile(filename=inner_name, mode="wb", fileobj=out) as gz:
        gz.write(buffer.getvalue())
    return out.getvalue()
