"""A start prints the library's own lines, not torch's, TorchRL's or ALE's start-up lines;
``-v`` (``TORCHRL_SAEV_VERBOSE=1``) shows them again."""

from __future__ import annotations

import logging
import os
import subprocess
import sys

import pytest
from test_train_sil import SIL_SMOKE, logged

from torchrl_saev import quiet
from torchrl_saev.cli.errors import take_verbose_flag
from torchrl_saev.training.collector import whole_batches

ALE_BANNER = "A.L.E: Arcade Learning Environment"
#: each hidden line as the smoke run would print it, and what prints it
HIDDEN = {
    ALE_BANNER: "ale-py, in each process at its first ALE",
    "[Powered by Stella]": "ale-py, the banner's second line",
    "No CUDA runtime is found": "torch.utils.cpp_extension, compiling for the CPU",
    "Profiler record function": "dynamo, compiling the optimizer's step",
    "Initialized LazyTensorStorage": "TorchRL, the SIL memory's first episode",
    "not exactly divisible by frames_per_batch": "TorchRL, total_steps=2020 in batches of 40",
}


def quiet_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != quiet.VERBOSE_ENV}
    return {**env, **extra}


@pytest.mark.slow
def test_the_smoke_run_prints_none_of_the_libraries_start_lines(tmp_path):
    run_dir = tmp_path / "run"
    # CUDA_HOME found and no GPU: where torch prints "No CUDA runtime is found"
    env = quiet_env(CUDA_HOME=str(tmp_path))
    cmd = [sys.executable, "-m", "torchrl_saev.train", *SIL_SMOKE]
    cmd += [f"run_dir={run_dir}", "total_steps=2020", "eval.steps=100"]
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]
    printed = proc.stderr + proc.stdout  # TorchRL's logger writes to stdout
    assert "final testing score" in printed  # the run's own lines are there
    assert logged(run_dir, "memory_size")[-1] > 0  # its SIL memory's storage was made
    shown = {line: why for line, why in HIDDEN.items() if line in printed}
    assert shown == {}, printed[-4000:]


#: a spawned actor's first ALE, and a command's (the game's actions, read before any env)
FIRST_ALE = {
    "env factory": "from torchrl_saev.envs.atari import make_gym_atari_env as make\nmake('Pong')",
    "command start": "from torchrl_saev.quiet import hide_library_lines\n"
    "from torchrl_saev.envs import minimal_action_set\n"
    "hide_library_lines()\n"
    "minimal_action_set('Pong')",
}


def ale_banner_printed(code: str, env: dict[str, str]) -> bool:
    """Whether a fresh process running ``code`` prints ALE's banner."""
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return ALE_BANNER in proc.stderr


@pytest.mark.parametrize("first", FIRST_ALE)
def test_ales_banner_is_hidden_unless_verbose(first):
    assert not ale_banner_printed(FIRST_ALE[first], quiet_env())
    assert ale_banner_printed(FIRST_ALE[first], quiet_env(**{quiet.VERBOSE_ENV: "1"}))


def unset(monkeypatch, *names: str) -> None:
    for name in names:
        monkeypatch.setenv(name, "")  # recorded: what the test itself sets is undone too
        monkeypatch.delenv(name)


def test_the_verbose_flag_reaches_the_processes_spawned_later(monkeypatch):
    unset(monkeypatch, quiet.VERBOSE_ENV, "HYDRA_FULL_ERROR")
    assert take_verbose_flag(["train.py", "+exp=smoke"]) == ["train.py", "+exp=smoke"]
    assert not quiet.verbose()
    assert take_verbose_flag(["train.py", "-v", "+exp=smoke"]) == ["train.py", "+exp=smoke"]
    assert os.environ[quiet.VERBOSE_ENV] == "1" and quiet.verbose()
    assert os.environ["HYDRA_FULL_ERROR"] == "1"  # the traceback, as before


#: (logger, message, args) as torch 2.14 and TorchRL 0.15 log them
LIBRARY_LINES = [
    ("torch.utils.cpp_extension", "No CUDA runtime is found, using CUDA_HOME='%s'", ("/usr",)),
    (
        "torch._dynamo.variables.ctx_manager",
        "Profiler record function %s will be ignored",
        ("<class 'torch.autograd.profiler.record_function'>",),
    ),
    ("torchrl", "Initialized LazyTensorStorage with torch.Size([1000000]) shape", ()),
    ("torchrl", "Initialized LazyMemmapStorage with torch.Size([64]) shape", ()),
]
#: other lines of the same loggers, which stay
OTHER_LINES = [
    ("torch.utils.cpp_extension", "Error checking compiler version for %s", ("c++",)),
    ("torch._dynamo.variables.ctx_manager", "Profiler function %s will be ignored", ("f",)),
    ("torchrl", "Replay buffer is not shared. Sharing it.", ()),
]


def passes(logger: str, msg: str, args: tuple) -> bool:
    record = logging.LogRecord(logger, logging.WARNING, __file__, 1, msg, args, None)
    return bool(logging.getLogger(logger).filter(record))


@pytest.fixture
def logger_filters():
    """Puts the filters of the loggers :func:`quiet.hide_library_lines` touches back."""
    saved = {name: list(logging.getLogger(name).filters) for name in quiet.HIDDEN_LINES}
    yield
    for name, filters in saved.items():
        logging.getLogger(name).filters[:] = filters


@pytest.mark.parametrize("verbose", [False, True])
def test_only_those_lines_are_hidden_and_verbose_shows_them(verbose, monkeypatch, logger_filters):
    for name in quiet.HIDDEN_LINES:
        logging.getLogger(name).filters.clear()
    if verbose:
        monkeypatch.setenv(quiet.VERBOSE_ENV, "1")
    else:
        unset(monkeypatch, quiet.VERBOSE_ENV)
    quiet.hide_library_lines()
    quiet.hide_library_lines()  # a second start in the same process (a Hydra sweep)
    assert [passes(*line) for line in LIBRARY_LINES] == [verbose] * len(LIBRARY_LINES)
    assert all(passes(*line) for line in OTHER_LINES)
    assert sum(len(logging.getLogger(n).filters) for n in quiet.HIDDEN_LINES) == (
        0 if verbose else 3
    )


def test_the_collectors_bound_is_whole_batches():
    # TorchRL warns where total_frames is not a multiple of frames_per_batch; the collector
    # yields whole batches either way: 1020 steps in batches of 40 end after 26 of them
    assert whole_batches(1020, 40) == 1040
    assert whole_batches(1040, 40) == 1040
    assert whole_batches(3000, 80) == 3040
    assert whole_batches(1, 320) == 320
