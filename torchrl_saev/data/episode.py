"""Reading and checking one demonstration episode, and turning it into TorchRL rows.

The files store a replay memory in the order it was recorded (the layout of the
DQN replay memory by N. Sprague the recorder was built on): row ``i`` holds image
``i``, the action that *led to* it, the reward of that action, whether the life
or game ended with it, and the lives and emulator state shown in it. At every
segment start (the game's start and after each life loss) the recorder wrote the
reset frame ``phi_length`` times, so a 4-frame stack of the first state is four
copies of it (this module calls those rows the *reset fill*).

:func:`episode_rows` re-aligns the memory to TorchRL's convention, one row per
stored state: ``pixels`` is image ``i``, ``action`` the action the human took in
that state (stored at ``i + 1``), ``reward``/``terminated``/``done`` the outcome
of that action (what TorchRL keeps under ``"next"``). This is also how the
original code read the memory (``a0 = actions[end_index + 1]``,
``G = returns[end_index + 1]``).
"""

from __future__ import annotations

import gzip
import io
import zlib
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.data.layout import DemoRecord, EpisodeFiles
from torchrl_saev.data.unpickler import safe_load_pickle
from torchrl_saev.envs.frames import DEMO_SIZE
from torchrl_saev.envs.games import minimal_action_set

_ARRAY_KEYS = ("actions", "rewards", "terminal", "lives", "full_state")
_SCALAR_KEYS = ("num_actions", "phi_length")


@dataclass(frozen=True)
class EpisodeMemory:
    """The arrays of one ``.pkl`` as recorded (row ``i`` = image ``i``), checked."""

    actions: np.ndarray  # [N] index into the minimal action set
    rewards: np.ndarray  # [N] float32, raw game points
    terminal: np.ndarray  # [N] bool, life loss or game over
    lives: np.ndarray  # [N]
    full_state: np.ndarray  # [N, W] emulator state, identical across a reset fill
    phi_length: int

    def __len__(self) -> int:
        return len(self.actions)


def read_memory(path: Path, game: str) -> EpisodeMemory:
    """Loads and checks a ``.pkl`` (restricted unpickler) for ``game``.

    Raises:
        DemoDataError: naming ``path`` and the key or value that is wrong.
    """
    memory = safe_load_pickle(path)
    if not isinstance(memory, dict):
        raise DemoDataError(f"{path}: expected a dict, got {type(memory).__name__}")
    missing = [k for k in (*_ARRAY_KEYS, *_SCALAR_KEYS) if k not in memory]
    if missing:
        raise DemoDataError(f"{path}: missing keys {missing}")
    arrays = {k: np.asarray(memory[k]) for k in _ARRAY_KEYS}
    size = len(arrays["actions"])
    for key, array in arrays.items():
        if array.ndim != (2 if key == "full_state" else 1) or len(array) != size:
            raise DemoDataError(
                f"{path}: {key!r} has shape {array.shape}, expected {size} rows like 'actions'"
            )
    num_actions = len(minimal_action_set(game))
    if int(memory["num_actions"]) != num_actions:
        raise DemoDataError(
            f"{path}: num_actions is {memory['num_actions']} but {game}'s minimal action set "
            f"has {num_actions} actions"
        )
    _check_values(path, arrays, game, num_actions)
    return EpisodeMemory(
        actions=arrays["actions"],
        rewards=arrays["rewards"].astype(np.float32),
        terminal=arrays["terminal"].astype(bool),
        lives=arrays["lives"],
        full_state=arrays["full_state"],
        phi_length=int(memory["phi_length"]),
    )


def _check_values(path: Path, arrays: dict[str, np.ndarray], game: str, num_actions: int) -> None:
    """Raises DemoDataError naming ``path`` and the field whose values cannot be right.

    A float or negative action would index the wrong (or no) action downstream, and a
    NaN reward poisons every return before it, so they are refused here, not in training.
    """
    actions, rewards, lives = arrays["actions"], arrays["rewards"], arrays["lives"]
    if not np.issubdtype(actions.dtype, np.integer):
        raise DemoDataError(f"{path}: 'actions' must be integers, got {actions.dtype}")
    bad = np.flatnonzero((actions < 0) | (actions >= num_actions))
    if bad.size:
        raise DemoDataError(
            f"{path}: action {actions[bad[0]]} at row {bad[0]} is outside {game}'s "
            f"minimal action set (0..{num_actions - 1})"
        )
    if not (np.issubdtype(rewards.dtype, np.integer) or np.issubdtype(rewards.dtype, np.floating)):
        raise DemoDataError(f"{path}: 'rewards' must be numbers, got {rewards.dtype}")
    bad = np.flatnonzero(~np.isfinite(rewards))
    if bad.size:
        raise DemoDataError(f"{path}: reward {rewards[bad[0]]} at row {bad[0]} is not finite")
    if not np.issubdtype(lives.dtype, np.integer):
        raise DemoDataError(f"{path}: 'lives' must be integers, got {lives.dtype}")
    bad = np.flatnonzero(lives < 0)
    if bad.size:
        raise DemoDataError(f"{path}: lives {lives[bad[0]]} at row {bad[0]} is negative")


def read_images(path: Path) -> np.ndarray:
    """The ``images`` dataset, uint8 ``[N, 84, 84]``, of a gzipped HDF5 file.

    Raises:
        DemoDataError: missing file, truncated or corrupt gzip, not HDF5, no
            ``images`` dataset, or images of the wrong shape or dtype.
    """
    if not path.is_file():
        raise DemoDataError(f"{path}: file missing")
    try:
        raw = gzip.decompress(path.read_bytes())
    except (EOFError, OSError, zlib.error) as err:
        raise DemoDataError(f"{path}: truncated or corrupt gzip ({err})") from err
    try:
        with h5py.File(io.BytesIO(raw), "r") as h5:
            if "images" not in h5:
                raise DemoDataError(f"{path}: HDF5 has no dataset 'images' (has {list(h5)})")
            images = h5["images"][()]
    except OSError as err:
        raise DemoDataError(f"{path}: not a readable HDF5 file ({err})") from err
    expected = (DEMO_SIZE, DEMO_SIZE)
    if images.ndim != 3 or images.shape[1:] != expected or images.dtype != np.uint8:
        raise DemoDataError(
            f"{path}: 'images' is {images.dtype} {images.shape}, expected uint8 [N, 84, 84]"
        )
    return images


def read_episode(
    files: EpisodeFiles, record: DemoRecord, game: str
) -> tuple[EpisodeMemory, np.ndarray]:
    """Memory and images of ``record``, checked against each other and ``demo.db``.

    Raises:
        DemoDataError: naming the file and what is wrong.
    """
    if not files.folder.is_dir():
        raise DemoDataError(
            f"{files.folder}: data folder missing for demo.db id {record.id} ({record.datetime})"
        )
    memory = read_memory(files.pkl, game)
    images = read_images(files.images)
    if len(images) != len(memory):
        raise DemoDataError(
            f"{files.images}: {len(images)} images but {files.pkl} has {len(memory)} rows"
        )
    if len(memory) != record.states:
        raise DemoDataError(
            f"{files.pkl}: {len(memory)} rows but demo.db id {record.id} says memory_size "
            f"{record.states}"
        )
    if len(memory) < 2:
        raise DemoDataError(f"{files.pkl}: {len(memory)} rows, an episode needs at least 2")
    return memory, images


def _reset_fill(memory: EpisodeMemory, images: np.ndarray) -> np.ndarray:
    """True at the copies of a segment's first state that precede its last copy."""
    fill = np.zeros(len(memory), dtype=bool)
    starts = np.concatenate([[0], np.flatnonzero(memory.terminal[:-1]) + 1])
    for start in starts:
        end = min(start + memory.phi_length, len(memory))
        copies = 1
        # copies have the same emulator state and frame; a real step changes the state
        while (
            start + copies < end
            and np.array_equal(memory.full_state[start + copies], memory.full_state[start])
            and np.array_equal(images[start + copies], images[start])
        ):
            copies += 1
        fill[start : start + copies - 1] = True
    return fill


def episode_rows(memory: EpisodeMemory, images: np.ndarray) -> dict[str, np.ndarray]:
    """TorchRL-aligned rows of one episode (see the module docstring), without pixels.

    ``mask`` is False on rows that are not a decision of the player: the reset
    fill copies before a segment's last one, the frame shown after a life loss
    or game over (``terminal`` in the file; nothing is played from it), and the
    last row. Those rows get ``action`` 0 and ``reward`` 0 from the shift.
    """
    size = len(memory)
    action = np.zeros(size, dtype=np.int64)
    reward = np.zeros(size, dtype=np.float32)
    terminated = np.zeros(size, dtype=bool)
    done = np.zeros(size, dtype=bool)
    action[:-1] = memory.actions[1:]
    reward[:-1] = memory.rewards[1:]
    terminated[:-1] = memory.terminal[1:]
    done[-2] = True
    mask = ~(memory.terminal | _reset_fill(memory, images))
    mask[-1] = False
    return {
        "action": action,
        "reward": reward,
        "terminated": terminated,
        "done": done,
        "lives": memory.lives.astype(np.int64),
        "step": np.arange(size, dtype=np.int64),
        "mask": mask,
    }
