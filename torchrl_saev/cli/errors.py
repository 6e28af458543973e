"""The commands' error boundary: the library's own errors reach the user as one line.

Every command (``train``, ``pretrain``, ``report``, ``demos``, ``record``, ``play``,
``inspect``) runs its work inside :func:`reported_errors` or :func:`run_command`. An error
of the library (a setting, a download, a checkpoint, the demonstrations, a resume, a
transfer, a report, a missing extra) is printed as
``<command>: error: <message>`` on stderr, with what to do, and the command exits with
code 2; a full disk ends a run that had started, with code 1. Hydra's traceback and its
"Set the environment variable HYDRA_FULL_ERROR=1" hint are not shown, since the message
already names the file, key or value. ``HYDRA_FULL_ERROR=1`` or ``-v`` shows the
traceback; ``-v`` also shows the other libraries' start-up lines that
:mod:`torchrl_saev.quiet` hides. Any other exception is a bug or an unforeseen failure
and keeps its traceback.
``train`` also ends on SIGTERM (a scheduler's stop) through ``SystemExit`` with code 143
(:func:`sigterm_as_exit`), so that it shuts its actors and its testing process down.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator

from torchrl_saev.artefacts.checkpoint import CheckpointError
from torchrl_saev.artefacts.game_video import VideoUnavailable
from torchrl_saev.artefacts.run_dir import ConfigFileError
from torchrl_saev.data.cache import CacheError
from torchrl_saev.data.download import DownloadError
from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.envs.games import UnknownGameError
from torchrl_saev.pretraining.transfer import TransferError
from torchrl_saev.quiet import set_verbose
from torchrl_saev.reporting.runs import ReportError
from torchrl_saev.return_space import ReturnSpaceError
from torchrl_saev.settings.errors import SettingsError
from torchrl_saev.settings.typed import ConfigError
from torchrl_saev.training.resume import ResumeError

#: the library's own errors, each with what the user can do about it when the message
#: does not already say
USER_ERRORS: dict[type[Exception], str] = {
    SettingsError: "",
    ConfigError: "",
    UnknownGameError: "",
    VideoUnavailable: "",
    DownloadError: (
        "check the network, or download elsewhere and set demos.root= to the copy "
        "(python -m torchrl_saev.demos download --game <game> --root <dir>)"
    ),
    DemoDataError: "",
    CacheError: "delete the cache folder it names; it is rebuilt",
    CheckpointError: "",
    ResumeError: "",
    TransferError: "",
    ReturnSpaceError: "",
    ReportError: "",
    ConfigFileError: "",
}
EXIT_USER_ERROR = 2
EXIT_FAILED_RUN = 1
EXIT_TERMINATED = 128 + signal.SIGTERM
VERBOSE_FLAGS = ("-v", "--verbose")


def wants_traceback() -> bool:
    """``HYDRA_FULL_ERROR=1`` (or ``-v``, which :func:`take_verbose_flag` turns into it)."""
    return os.environ.get("HYDRA_FULL_ERROR") == "1"


def take_verbose_flag(argv: list[str]) -> list[str]:
    """Removes ``-v``/``--verbose`` from a Hydra command line (Hydra would refuse it) and
    asks for tracebacks through ``HYDRA_FULL_ERROR=1``, which Hydra honours too, and for
    the other libraries' start-up lines (:func:`~torchrl_saev.quiet.set_verbose`)."""
    kept = [a for a in argv if a not in VERBOSE_FLAGS]
    if len(kept) != len(argv):
        os.environ["HYDRA_FULL_ERROR"] = "1"
        set_verbose()
    return kept


def one_line(err: BaseException) -> list[str]:
    """The message of ``err`` as the user sees it: a line per problem of a
    :class:`SettingsError`, else one line, with the hint of :data:`USER_ERRORS`."""
    if isinstance(err, SettingsError):
        return list(err.problems)
    text = "; ".join(line.strip() for line in str(err).splitlines() if line.strip())
    hint = next((h for cls, h in USER_ERRORS.items() if isinstance(err, cls)), "")
    return [f"{text} ({hint})" if hint else text]


def _is_full_disk(err: BaseException) -> bool:
    return isinstance(err, OSError) and err.errno == errno.ENOSPC


def report_error(command: str, err: Exception, *, verbose: bool = False) -> int | None:
    """Prints ``err`` as ``<command>: error: ...`` lines on stderr and returns the exit code
    (2, or 1 for a full disk) when it is the library's own and no traceback is wanted;
    ``None`` (nothing printed) for any other exception."""
    user = isinstance(err, tuple(USER_ERRORS))
    if not (user or _is_full_disk(err)) or verbose or wants_traceback():
        return None
    lines = one_line(err) if user else [f"{err.strerror} (free some space, then resume)"]
    for line in lines:
        print(f"{command}: error: {line}", file=sys.stderr)
    return EXIT_USER_ERROR if user else EXIT_FAILED_RUN


def _in_a_sweep() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


@contextlib.contextmanager
def reported_errors(command: str) -> Iterator[None]:
    """For the Hydra commands: the library's errors raised inside end the process through
    ``SystemExit`` with :func:`report_error`'s code, before Hydra prints a traceback.
    In a sweep (``-m``) they propagate: the launcher records the job as failed, and
    ``SystemExit`` would end the other jobs too."""
    try:
        yield
    except Exception as err:
        code = None if _in_a_sweep() else report_error(command, err)
        if code is None:
            raise
        raise SystemExit(code) from None


def run_command(command: str, work: Callable[[], int], *, verbose: bool = False) -> int:
    """For the argparse commands: ``work()``'s exit code, or :func:`report_error`'s."""
    try:
        return work()
    except Exception as err:
        code = report_error(command, err, verbose=verbose)
        if code is None:
            raise
        return code


def _exit_terminated(signum: int, frame: object) -> None:
    raise SystemExit(EXIT_TERMINATED)


@contextlib.contextmanager
def sigterm_as_exit() -> Iterator[None]:
    """SIGTERM raises ``SystemExit(143)`` inside: Python's default ends the process at once
    and leaves its spawned collector workers and testing process running on until they
    notice (seconds of two busy cores, measured), where the exit runs the ``finally``
    blocks that shut them down. The run resumes from its last checkpoint, as after a kill.
    A handler already installed stays (submitit's, in a SLURM job, lets its requeue
    finish), and only the main thread can take signals: there this does nothing."""
    in_main = threading.current_thread() is threading.main_thread()
    if not in_main or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return
    previous = signal.signal(signal.SIGTERM, _exit_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
