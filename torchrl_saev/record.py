"""Record human demonstrations: ``python -m torchrl_saev.record game=MsPacman``.

Opens a pygame window; arrow keys move, space fires (combinations play the
game's compound actions), P pauses, Esc or Q quits. Each episode is written in
the public demonstrations' layout under ``root`` (see ``conf/record.yaml``),
so :class:`torchrl_saev.data.AtariHumanDemos` and ``python -m torchrl_saev.demos
stats`` read it like the downloaded data.
"""

from __future__ import annotations

import datetime as dt
import logging
import socket
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig

from torchrl_saev.cli.errors import reported_errors, take_verbose_flag
from torchrl_saev.recording.keys import KeySource
from torchrl_saev.recording.session import RecordingSession
from torchrl_saev.recording.states import RecordedEpisode
from torchrl_saev.recording.writer import MIN_STATES, DemoWriter, WrittenEpisode
from torchrl_saev.settings.packaged_conf import CONFIG_PATH

logger = logging.getLogger("torchrl_saev.record")


def record(cfg: DictConfig, keys: KeySource | None = None) -> list[WrittenEpisode]:
    """Plays and writes ``cfg.episodes`` episodes (fewer if the player quits).

    ``keys`` replaces the keyboard (e.g. :class:`~torchrl_saev.recording.ScriptedKeys`).
    """
    host = cfg.host or socket.gethostname()
    writer = DemoWriter(
        cfg.root, cfg.game, host, fps=cfg.fps, time_limit_minutes=cfg.time_limit_minutes
    )
    session_start = dt.datetime.now()
    log_path = writer.log_path(session_start)
    handlers = _start_logging(log_path)
    written = []
    try:
        session = RecordingSession(
            cfg.game,
            fps=cfg.fps,
            time_limit_minutes=cfg.time_limit_minutes,
            scale=cfg.scale,
            realtime=cfg.realtime,
            keys=keys,
        )
        logger.info("Recording %s into %s", writer.env_id, writer.folder)
        logger.info("Actions: %s", list(session.keymap.meanings))
        with session:
            for k in range(cfg.episodes):
                title = f"Episode {k + 1}/{cfg.episodes}"
                episode = session.play_episode(seed=cfg.seed + k, title=title)
                if episode.size < MIN_STATES:
                    logger.info(
                        "%s: quit after %d frames; nothing written", title, episode.total_steps
                    )
                    break
                written.append(writer.write(episode, log_file=log_path.name))
                _log_episode(title, episode, written[-1], writer.db_path)
                if session.quit:
                    break
    finally:
        _stop_logging(handlers)
    return written


def _log_episode(title: str, episode: RecordedEpisode, out: WrittenEpisode, db: Path) -> None:
    how = "quit, last state marked terminal" if episode.quit else "complete"
    logger.info("%s (%s): id %d in %s", title, how, out.id, db)
    logger.info("Duration: %s", episode.end_time - episode.start_time)
    logger.info("Total steps: %d", episode.total_steps)
    logger.info("Total reward: %s", out.total_reward)
    logger.info("Total Replay memory saved: %d", out.size)
    logger.info("Wrote %s and %s", out.pkl, out.images)


def _start_logging(log_path: Path) -> list[logging.Handler]:
    log_path.parent.mkdir(parents=True, exist_ok=True)
    formatter = logging.Formatter("%(asctime)s - %(name)s - %(levelname)s - %(message)s")
    handlers: list[logging.Handler] = [logging.FileHandler(log_path), logging.StreamHandler()]
    for handler in handlers:
        handler.setFormatter(formatter)
        logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    return handlers


def _stop_logging(handlers: list[logging.Handler]) -> None:
    for handler in handlers:
        logger.removeHandler(handler)
        handler.close()


@hydra.main(version_base=None, config_path=CONFIG_PATH, config_name="record")
def main(cfg: DictConfig) -> None:
    with reported_errors("record"):
        record(cfg)


if __name__ == "__main__":
    sys.argv[:] = take_verbose_flag(sys.argv)
    main()
