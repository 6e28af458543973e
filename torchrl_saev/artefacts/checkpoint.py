"""Atomic, resumable checkpoints.

A checkpoint is written to a temporary file in the same directory, flushed and
fsync'ed, then renamed over the old one, so killing the process at any moment
leaves either the previous checkpoint or the new one, never a torn file. Loading
uses ``torch.load(weights_only=True)``: a checkpoint holds tensors and plain
Python values only, so a file from elsewhere cannot run code.

TorchRL 0.15's ``torchrl.checkpoint`` does the same job with another format (a
directory per checkpoint with a JSON manifest); this module keeps the one-file format so
that every checkpoint written before keeps loading, the SIL memory beside it stays one
memory-mapped file, and a full disk is named as such. What it adopts from TorchRL is the
RNG state (:func:`rng_state`). Its ``StopOnSignal`` (a SIGTERM turned into a checkpoint
at the next loop boundary) is not used: a run checkpoints at its testing steps only (each
checkpoint holds the policy its step's test plays, and a resume replays that test and
rewinds the logs to it), so a stop between tests has no checkpoint to write. A SIGTERM
ends a run as a kill does, and the same command continues it from its last testing step
(``tests/test_train_faults.py``).

Test hook: ``TORCHRL_SAEV_SLOW_WRITES=<seconds>`` makes every atomic write wait
that long between writing its temp file and renaming it, so that a fault test can
kill the process while a checkpoint or the SIL memory is being written.
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

#: accelerators whose RNG state GlobalRNGState saves, with how to tell they are here
_ACCELERATORS = {
    "torch_cuda": lambda: torch.cuda.is_available(),
    "torch_xpu": lambda: hasattr(torch, "xpu") and torch.xpu.is_available(),
    "torch_mps": lambda: torch.backends.mps.is_available(),
}


def rng_state() -> dict[str, Any]:
    """Every process-global RNG's state: Python's, NumPy's, torch's CPU generator and
    those of initialised accelerators (TorchRL's :class:`~torchrl.checkpoint.GlobalRNGState`),
    as plain values and tensors that ``torch.load(weights_only=True)`` reads."""
    # imported here: torchrl's import costs ~3 s, which the modules that only read run
    # directories through this one (reports, manifests) would pay for nothing
    from torchrl.checkpoint import GlobalRNGState

    return GlobalRNGState().state_dict()


def restore_rng(saved: dict[str, Any] | torch.Tensor) -> None:
    """Puts back what :func:`rng_state` saved. A checkpoint from before it holds torch's
    CPU generator alone (a tensor). An accelerator's state is left out where this machine
    has none, since a run may resume on another device (GlobalRNGState would refuse it)."""
    if isinstance(saved, torch.Tensor):
        torch.set_rng_state(saved)
        return
    from torchrl.checkpoint import GlobalRNGState

    here = {k: v for k, v in saved.items() if k not in _ACCELERATORS or _ACCELERATORS[k]()}
    GlobalRNGState().load_state_dict(here)


class CheckpointError(RuntimeError):
    """A checkpoint that is missing, unreadable or not what the caller expects."""


#: free bytes below which a failed write is taken for a full disk: torch's zip writer
#: reports one as a bare ``RuntimeError`` ("unexpected pos"), without the errno
FULL_DISK_BYTES = 1 << 20


def _mount_point(path: Path) -> Path:
    path = path.resolve()
    while not os.path.ismount(path):
        path = path.parent
    return path


def _out_of_space(err: BaseException, directory: Path) -> bool:
    if isinstance(err, OSError):
        return err.errno == errno.ENOSPC
    if isinstance(err, RuntimeError):
        try:
            return shutil.disk_usage(directory).free < FULL_DISK_BYTES
        except OSError:
            return False
    return False


def _umask() -> int:
    # os.umask can only be read by setting it: read once, at import, and set straight back
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: what ``open(path, "w")`` gives a new file; ``mkstemp``'s temp files are 0600, which
#: would leave every checkpoint, scores.csv and published network unreadable to the group
FILE_MODE = 0o666 & ~_umask()


def atomic_write(path: str | os.PathLike, write) -> Path:
    """Calls ``write(file_object)`` on a temp file beside ``path`` then renames it to ``path``,
    with the permissions ``open(path, "w")`` would give it.

    A full disk raises ``OSError(errno.ENOSPC, "no space left on <mount point> while
    writing <path>")``, however ``write`` reported it; the temp file is removed and
    ``path`` keeps its previous content."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            time.sleep(float(os.environ.get("TORCHRL_SAEV_SLOW_WRITES", 0)))
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException as err:
        # measured before the temp file is removed, which frees what it took
        full = _out_of_space(err, path.parent)
        Path(tmp).unlink(missing_ok=True)
        if full:
            where = _mount_point(path.parent)
            raise OSError(errno.ENOSPC, f"no space left on {where} while writing {path}") from err
        raise
    return path


def remove_stale_temps(directory: str | os.PathLike) -> list[Path]:
    """Deletes the temp files of writes a killed process never finished."""
    stale = sorted(Path(directory).glob(".*.tmp"))
    for path in stale:
        path.unlink(missing_ok=True)
    return stale


def save_checkpoint(state: dict[str, Any], path: str | os.PathLike) -> Path:
    """Atomically saves ``state`` (tensors, state dicts and plain values) to ``path``."""
    return atomic_write(path, lambda f: torch.save(state, f))


def load_checkpoint(path: str | os.PathLike, map_location: str | torch.device = "cpu") -> dict:
    """Loads a checkpoint written by :func:`save_checkpoint`, without unpickling code."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        return torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # torch raises several types for a torn or foreign file
        raise CheckpointError(f"checkpoint {path} cannot be read: {read_failure(err)}") from err


def read_failure(err: BaseException) -> str:
    """Why ``torch.load`` failed, in a few words: its weights-only refusal is a dozen
    lines of advice about ``weights_only=False``, which must not be followed for a file
    of unknown origin, and its message alone can be a bare number (a wrong magic number)."""
    text = str(err).strip()
    if "Weights only load failed" in text:
        return (
            "it is not a torch file, or holds more than tensors and plain values "
            "(torch.load(weights_only=True) refused it)"
        )
    first = text.splitlines()[0] if text else ""
    return f"{type(err).__name__}: {first}"
