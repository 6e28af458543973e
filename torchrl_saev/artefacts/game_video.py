"""Videos of played games: the raw RGB screens streamed to an mp4, and the logger's copy.

Why imageio-ffmpeg and not TorchRL's ``VideoRecorder`` transform: the testing loop is a
plain gymnasium loop with no TorchRL transform in it (``testing_score.py``: the
tensordict work would cost half again per step), and ``VideoRecorder`` keeps every frame
in memory until it dumps them (a 5,000-step Pong game of 210x160 RGB screens is 500 MB).
``imageio_ffmpeg.write_frames`` streams each frame to an ffmpeg process, which encodes
while the game goes on, and ships its own ffmpeg binary.

One frame per agent step, the max of the step's last two screens (what the observation
is made from: MsPacman's ghosts flicker between frames). An agent step is 4 ALE frames of
a 60 Hz console, so 15 frames/s is real time.
"""

from __future__ import annotations

import importlib
import logging
import threading
from pathlib import Path
from types import ModuleType

import numpy as np
import torch
from torchrl.record.loggers import Logger, TensorboardLogger, WandbLogger

FPS = 15
#: the logger's copy is the recorded game's first minute: TorchRL's loggers take the video
#: as one tensor in memory, and TensorBoard stores it as a GIF (seconds per hundred frames)
LOGGED_FRAMES = 60 * FPS
EXTRA = "pip install 'torchrl_saev[video]'"

log = logging.getLogger(__name__)


class VideoUnavailable(ImportError):
    """A package that videos need is not installed; the message names the extra."""


def _require(module: str, what: str) -> ModuleType:
    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise VideoUnavailable(f"{what} needs the {module} package: {EXTRA}") from err


def video_problem() -> str | None:
    """Why videos cannot be written here, or ``None``."""
    try:
        _require("imageio_ffmpeg", "eval.video")
    except VideoUnavailable as err:
        return str(err)
    return None


class GameVideo:
    """An mp4 written frame by frame into ``draft``, renamed by :meth:`finish`.

    The file under its final name is always complete: a test killed while it records
    leaves only the draft, which the next recording of that step replaces.

    Args:
        draft: where the frames go while recording.
        fps: frames per second of the file (:data:`FPS`: real time at one frame per step).
    """

    def __init__(self, draft: Path, fps: int = FPS):
        self.draft = Path(draft)
        self.fps = fps
        self.frames = 0
        self.score: float | None = None  # of the recorded game, set by end_game
        self._writer = None

    @property
    def recording(self) -> bool:
        return self.score is None

    def add(self, frame: np.ndarray) -> None:
        """Appends one ``[H, W, 3]`` uint8 RGB frame."""
        if self._writer is None:
            self._writer = self._open(frame.shape)
        self._writer.send(np.ascontiguousarray(frame))
        self.frames += 1

    def end_game(self, score: float) -> None:
        """Marks the game over: later frames are not recorded."""
        self.score = float(score)

    def finish(self, path: Path) -> Path:
        """Closes the file and moves it to ``path``."""
        self.close()
        path.parent.mkdir(parents=True, exist_ok=True)
        self.draft.replace(path)
        return path

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def _open(self, shape: tuple[int, ...]):
        ffmpeg = _require("imageio_ffmpeg", "a game video")
        height, width = shape[:2]
        self.draft.parent.mkdir(parents=True, exist_ok=True)
        writer = ffmpeg.write_frames(
            str(self.draft),
            (width, height),
            fps=self.fps,
            # 210x160 is not a multiple of 16: keep the true size, no rescaling
            macro_block_size=1,
            quality=None,
            output_params=["-crf", "23", "-f", "mp4"],
            ffmpeg_log_level="error",
        )
        writer.send(None)  # starts ffmpeg
        return writer


def read_video(path: Path, max_frames: int | None = None) -> torch.Tensor:
    """The mp4's frames as a ``[1, T, 3, H, W]`` uint8 tensor (TorchRL's video layout)."""
    ffmpeg = _require("imageio_ffmpeg", "reading a game video")
    reader = ffmpeg.read_frames(str(path))
    width, height = next(reader)["size"]
    frames = []
    for raw in reader:
        frames.append(np.frombuffer(raw, dtype=np.uint8).reshape(height, width, 3))
        if max_frames is not None and len(frames) >= max_frames:
            reader.close()
            break
    return torch.from_numpy(np.stack(frames)).permute(0, 3, 1, 2).unsqueeze(0)


def takes_videos(logger: Logger | None) -> bool:
    """TensorBoard and W&B show videos; the CSV and MLflow loggers of TorchRL store a
    tensor file instead, and the run directory's ``videos/`` already holds the mp4."""
    return isinstance(logger, (TensorboardLogger, WandbLogger))


class VideoLogging:
    """Hands each test's video to the logger in a thread of its own: reading the mp4 back
    and TensorBoard's GIF take seconds, which the trainer's loop must not wait for."""

    def __init__(self, logger: Logger, name: str = "test/video"):
        self.logger = logger
        self.name = name
        self._thread: threading.Thread | None = None

    def submit(self, path: Path, step: int) -> None:
        self.join()  # one at a time: the tests are minutes apart
        self._thread = threading.Thread(
            target=self._log, args=(path, step), name="video-logging", daemon=True
        )
        self._thread.start()

    def _log(self, path: Path, step: int) -> None:
        try:
            clip = read_video(path, LOGGED_FRAMES)
            self.logger.log_video(self.name, clip, step=step, fps=FPS)
        except Exception as err:  # a video is not worth stopping the training for
            log.warning("the video %s did not reach the logger: %r", path, err)

    def join(self) -> None:
        if self._thread is not None:
            self._thread.join()
            self._thread = None
