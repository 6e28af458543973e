"""Every command turns the library's errors into one line on stderr and exit code 2; the
real commands run in subprocesses, as a user runs them."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys

import pytest

from torchrl_saev.cli.errors import USER_ERRORS, report_error, sigterm_as_exit
from torchrl_saev.data.download import DownloadError
from torchrl_saev.settings.checks import SettingsError

# an HTTP(S) proxy on a closed port: every download fails at once, online or not
OFFLINE = {"https_proxy": "http://127.0.0.1:9", "http_proxy": "http://127.0.0.1:9"}


def command(module: str, *args: str, cwd, env: dict | None = None) -> subprocess.CompletedProcess:
    full_env = {**os.environ, "TORCHRL_SAEV_CACHE": str(cwd / "cache")}
    full_env.pop("HYDRA_FULL_ERROR", None)
    full_env.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", f"torchrl_saev.{module}", *args],
        cwd=cwd,
        env=full_env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def assert_one_line(proc: subprocess.CompletedProcess, prefix: str, *fragments: str) -> str:
    lines = [line for line in proc.stderr.splitlines() if f"{prefix}: error:" in line]
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert len(lines) == 1, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and "HYDRA_FULL_ERROR" not in proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def broken_pong_copy(tmp_path):
    """A demonstrations root whose Pong demo.db is not SQLite."""
    game = tmp_path / "broken" / "PongNoFrameskip_v4"
    game.mkdir(parents=True)
    (game / "demo.db").write_bytes(b"not a database")
    return tmp_path / "broken"


CASES = {
    # command, kind: (module, arguments, extra env, fragments the line names)
    "train-settings": ("train", ["+exp=smoke", "total_steps=0"], {}, ["total_steps=0"]),
    "train-resume": ("train", ["resume={tmp}/no_run"], {}, ["resume=", "does not exist"]),
    "train-download": (
        "train",
        ["+exp=mspacman", "demos.root={tmp}/empty", "pretrain.updates=10"],
        OFFLINE,
        ["cannot download", "demos.root="],
    ),
    "train-checkpoint": (
        "train",
        ["+exp=smoke", "pretrain=sl", "pretrain.checkpoint={tmp}/garbage.pt"],
        {},
        # torch's dozen lines of weights_only advice are not repeated
        ["pretrain.checkpoint=", "garbage.pt", "(torch.load(weights_only=True) refused it)"],
    ),
    "pretrain-settings": ("pretrain", ["pretrain=none"], {}, ["pretrain=none"]),
    "pretrain-resume": ("pretrain", ["resume={tmp}/no_run"], {}, ["does not exist"]),
    "pretrain-demos": (
        "pretrain",
        ["game=Pong", "pretrain=sl", "demos.root={tmp}/broken", "demos.download=false"],
        {},
        ["demo.db"],
    ),
    "report-report": ("report", ["{tmp}/no_runs_here"], {}, ["no_runs_here"]),
    "demos-download": (
        "demos",
        ["download", "--game", "Pong", "--root", "{tmp}/dl", "--base-url", "http://127.0.0.1:9"],
        {},
        ["127.0.0.1:9", "demos.root="],
    ),
    "demos-demos": ("demos", ["stats", "--root", "{tmp}/empty"], {}, ["empty"]),
    "record-game": ("record", ["game=NoSuchGame", "root={tmp}/rec"], {}, ["NoSuchGame"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_each_command_reports_the_librarys_errors_in_one_line(case, tmp_path):
    module, args, env, fragments = CASES[case]
    (tmp_path / "empty").mkdir()
    (tmp_path / "garbage.pt").write_bytes(b"not a checkpoint")
    broken_pong_copy(tmp_path)
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if module not in ("report", "demos"):  # the Hydra commands: no run directory in cwd
        args.append(f"hydra.run.dir={tmp_path / 'hydra'}")
    assert_one_line(command(module, *args, cwd=tmp_path, env=env), module, *fragments)


@pytest.mark.parametrize(("module", "prefix"), [("report", "report"), ("reporting.pages", "pages")])
def test_the_interval_statistics_without_rliable_name_the_missing_extra(module, prefix, tmp_path):
    """rliable hidden by a package of its name that cannot be imported, as when the
    `report` extra is not installed."""
    fake = tmp_path / "without_report_extra" / "rliable"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError(\"No module named 'rliable'\")\n")
    path = os.pathsep.join(filter(None, [str(fake.parent), os.environ.get("PYTHONPATH")]))
    args = ["--intervals", str(tmp_path)] if module == "report" else [str(tmp_path)]
    proc = command(module, *args, cwd=tmp_path, env={"PYTHONPATH": path})
    assert_one_line(proc, prefix, "rliable", "pip install 'torchrl_saev[report]'")


@pytest.mark.parametrize("how", ["env", "flag"])
def test_the_traceback_is_still_there_when_asked_for(how, tmp_path):
    env = {"HYDRA_FULL_ERROR": "1"} if how == "env" else {}
    flag = ["-v"] if how == "flag" else []
    proc = command("train", *flag, "+exp=smoke", "total_steps=0", cwd=tmp_path, env=env)
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr and "SettingsError" in proc.stderr
    proc = command("report", *flag, str(tmp_path / "none"), cwd=tmp_path, env=env)
    assert "Traceback" in proc.stderr and "ReportError" in proc.stderr


def test_an_unexpected_exception_keeps_its_traceback(capsys):
    assert report_error("train", KeyError("bug")) is None
    assert report_error("train", RuntimeError("bug")) is None
    assert capsys.readouterr().err == ""


def test_a_full_disk_ends_the_run_with_code_1_in_one_line(capsys):
    full = OSError(errno.ENOSPC, "no space left on / while writing /runs/x/checkpoints/last.pt")
    assert report_error("train", full) == 1
    assert capsys.readouterr().err == (
        "train: error: no space left on / while writing /runs/x/checkpoints/last.pt "
        "(free some space, then resume)\n"
    )


def test_messages_are_one_line_with_what_to_do(capsys):
    err = DownloadError("cannot download https://x/demo.db (offline?): refused\nmore")
    assert report_error("demos", err) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("demos: error: cannot download https://x/demo.db (offline?): refused;")
    assert "demos.root=" in line
    # a settings error keeps its one line per problem
    assert report_error("train", SettingsError(["a=1: bad", "b=2: bad"])) == 2
    assert capsys.readouterr().err.splitlines() == [
        "train: error: a=1: bad",
        "train: error: b=2: bad",
    ]
    assert DownloadError in USER_ERRORS


@pytest.fixture
def default_sigterm():
    """SIGTERM's default action, as in a command started from a shell (a test runner's
    worker may have its own handler)."""
    previous = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    signal.signal(signal.SIGTERM, previous)


def test_sigterm_inside_train_exits_with_143_and_the_handler_is_restored(default_sigterm):
    with pytest.raises(SystemExit) as stopped, sigterm_as_exit():
        signal.raise_signal(signal.SIGTERM)
    assert stopped.value.code == 143
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_sigterm_keeps_a_handler_already_installed(default_sigterm):
    """submitit's, in a SLURM job: it lets a requeue finish."""
    seen = []
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    try:
        with sigterm_as_exit():
            signal.raise_signal(signal.SIGTERM)
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, previous)
