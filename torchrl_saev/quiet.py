"""The other libraries' start-up lines that tell a user of this one nothing, hidden unless
verbose.

Hidden: ale-py's banner (``A.L.E: Arcade Learning Environment (version ...)`` and
``[Powered by Stella]``, which every process prints on making its first ALE); torch's
``No CUDA runtime is found, using CUDA_HOME=...`` (``torch.compile`` building for the CPU
on a machine that has a CUDA toolkit but no GPU) and ``Profiler record function ... will
be ignored`` (dynamo tracing the ``record_function`` that torch's optimizers wrap their
``step`` in); TorchRL's ``Initialized LazyTensorStorage with ... shape``. Every other
line of those loggers, and ALE's warnings and errors, still show. TorchRL's warning of a
``total_frames`` that is not whole batches is not hidden: the collector asks for whole
batches (:func:`~torchrl_saev.training.collector.whole_batches`).

``-v`` on a command line (:func:`~torchrl_saev.cli.errors.take_verbose_flag`), or
``TORCHRL_SAEV_VERBOSE=1``, shows them. It is an environment variable so that the
processes a run spawns (the collector's actors, the testing process) inherit it.
"""

from __future__ import annotations

import logging
import os

import ale_py

VERBOSE_ENV = "TORCHRL_SAEV_VERBOSE"

#: logger -> the beginnings of its messages that are hidden
HIDDEN_LINES: dict[str, tuple[str, ...]] = {
    "torch.utils.cpp_extension": ("No CUDA runtime is found",),
    "torch._dynamo.variables.ctx_manager": ("Profiler record function",),
    "torchrl": ("Initialized LazyTensorStorage", "Initialized LazyMemmapStorage"),
}


class HiddenLines(logging.Filter):
    """Drops the records whose message begins with one of ``beginnings``."""

    def __init__(self, beginnings: tuple[str, ...]):
        super().__init__()
        self.beginnings = beginnings

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith(self.beginnings)


# one filter per logger: adding it again is a no-op (``Filterer.addFilter``)
_FILTERS = {name: HiddenLines(beginnings) for name, beginnings in HIDDEN_LINES.items()}


def verbose() -> bool:
    """Whether the hidden lines are asked for (``TORCHRL_SAEV_VERBOSE=1``)."""
    return os.environ.get(VERBOSE_ENV) == "1"


def set_verbose() -> None:
    """Asks for the hidden lines in this process and in every process it spawns later."""
    os.environ[VERBOSE_ENV] = "1"


def hide_library_lines() -> None:
    """Hides :data:`HIDDEN_LINES` and ALE's banner in this process, unless :func:`verbose`.
    The commands call it first: this process makes an ALE to read a game's actions
    before any env. A filter on the logger itself: torch and TorchRL replace their
    loggers' handlers, never their filters."""
    if verbose():
        return
    for name, hidden in _FILTERS.items():
        logging.getLogger(name).addFilter(hidden)
    hide_ale_banner()


def hide_ale_banner() -> None:
    """ALE's info lines (its banner) off for the ALEs this process makes next, unless
    :func:`verbose`. ale-py's ``AtariEnv`` lowers them itself only after making its ALE,
    which prints the banner."""
    if not verbose():
        ale_py.ALEInterface.setLoggerMode(ale_py.LoggerMode.Warning)
