"""``logger.backend`` csv, tensorboard, wandb and mlflow: each records the testing scores
of ``scores.csv``, a resume logs into the same W&B / MLflow run, a fresh run logs its
config, and a backend without its package is one line naming the extra. No network: W&B
runs offline, MLflow on a sqlite store in ``tmp_path``."""

from __future__ import annotations

import importlib.util
import json
import struct
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from test_resume import cartpole_trainer
from train_runs import scores, train

from torchrl_saev.cli.errors import reported_errors
from torchrl_saev.loggers import LoggerSettings, logger_problems, make_logger
from torchrl_saev.pretrain import pretrain_job
from torchrl_saev.pretraining.loop import make_logger as make_pretrain_logger
from torchrl_saev.settings.checks import SettingsError, check_settings
from torchrl_saev.train import CONF_DIR
from torchrl_saev.training import background_testing as bt


@pytest.fixture(autouse=True)
def offline(tmp_path, monkeypatch) -> None:
    """W&B offline and quiet, its folders and MLflow's telemetry off, for this process and
    the runs it starts."""
    home = tmp_path / "wandb_home"
    for name in ("WANDB_DIR", "WANDB_CONFIG_DIR", "WANDB_CACHE_DIR", "WANDB_DATA_DIR"):
        monkeypatch.setenv(name, str(home))
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    monkeypatch.setenv("MLFLOW_DISABLE_TELEMETRY", "true")


def csv_scores(run_dir: Path) -> list[tuple[int, float]]:
    return [(int(r["step"]), float(r["score"])) for r in scores(run_dir)]


def result(step: int, score: float) -> bt.TestResult:
    return bt.TestResult(bt.TestRequest(step, 0.0, 10), bt.TestingScore(score, 1, 10), 0.1)


def assert_same_scores(logged: list[tuple[int, float]], run_dir: Path) -> None:
    """``logged`` are ``scores.csv``'s ``(step, score)``, which keeps 6 digits."""
    expected = csv_scores(run_dir)
    assert [step for step, _ in logged] == [step for step, _ in expected]
    assert [v for _, v in logged] == pytest.approx([v for _, v in expected], rel=1e-5)


def last_per_step(points: list[tuple[int, float]]) -> list[tuple[int, float]]:
    """Each step's last value: a resumed run's, where a backend keeps the points before it."""
    return sorted(dict(points).items())


# -- settings ---------------------------------------------------------------------------
def test_an_unknown_backend_or_mode_is_named_with_the_allowed_values(tmp_path):
    assert logger_problems(LoggerSettings(backend="neptune")) == [
        "logger.backend=neptune: expected csv, tensorboard, wandb or mlflow"
    ]
    assert logger_problems(LoggerSettings(backend="wandb", mode="later")) == [
        "logger.mode=later: expected online or offline"
    ]
    assert logger_problems(LoggerSettings(backend=None), optional=True) == []
    with pytest.raises(SettingsError, match="logger.backend=neptune: expected"):
        make_logger(LoggerSettings(backend="neptune"), "train", run_dir=tmp_path, log_dir=tmp_path)


def hide(monkeypatch, package: str) -> None:
    find_spec = importlib.util.find_spec  # the dev extra installs them all
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == package else find_spec(name, *a),
    )


@pytest.mark.parametrize(
    ("backend", "package"),
    [
        ("wandb", "wandb"),
        ("mlflow", "mlflow"),
        ("mlflow", "sqlalchemy"),
        ("tensorboard", "tensorboard"),
    ],
)
def test_a_backend_without_its_package_is_one_line_naming_the_extra(
    tmp_path, monkeypatch, capsys, backend, package
):
    hide(monkeypatch, package)
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)  # it would ask for the traceback
    line = (
        f"logger.backend={backend} needs {package}: the {package} package is not installed; "
        f"pip install 'torchrl_saev[{backend}]' (or use logger.backend=csv)"
    )
    settings = LoggerSettings(backend=backend)
    with pytest.raises(SettingsError) as err:
        make_logger(settings, "train", run_dir=tmp_path, log_dir=tmp_path)
    assert err.value.problems == [line]
    # the command stops before any work with that line
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose("config", overrides=[f"run_dir={tmp_path}", f"logger.backend={backend}"])
    with pytest.raises(SystemExit) as stopped, reported_errors("train"):
        check_settings(cfg)
    assert stopped.value.code == 2
    assert capsys.readouterr().err.splitlines() == [f"train: error: {line}"]


def test_mlflow_on_a_tracking_server_needs_no_sql_store(monkeypatch):
    hide(monkeypatch, "sqlalchemy")
    server = LoggerSettings(backend="mlflow", tracking_uri="http://localhost:5000")
    assert logger_problems(server) == []


# -- csv and tensorboard ----------------------------------------------------------------
def folders(root: Path) -> list[Path]:
    return sorted(p.relative_to(root) for p in root.rglob("*") if p.is_dir())


@pytest.mark.parametrize("backend", ["csv", "tensorboard"])
def test_a_fresh_run_logs_its_config_a_resumed_one_does_not(tmp_path, backend):
    if backend == "tensorboard":
        pytest.importorskip("tensorboard", reason="the optional extra torchrl_saev[tensorboard]")
    logs = tmp_path / "logs" / "train"
    first = cartpole_trainer(tmp_path, f"logger.backend={backend}")
    first.logger = first._make_logger()  # TensorBoard's add_hparams takes flat values only
    first.save()
    first.logger.close()
    logged = folders(logs)
    if backend == "csv":
        assert "algo.name: a3c" in (logs / "texts" / "hparams0.txt").read_text().splitlines()
    else:
        assert len(logged) == 1  # add_hparams writes a folder of its own
    second = cartpole_trainer(tmp_path, f"logger.backend={backend}")
    second.resume(tmp_path)
    second.logger = second._make_logger()
    second.logger.close()
    assert folders(logs) == logged
    if backend == "csv":
        assert [p.name for p in (logs / "texts").iterdir()] == ["hparams0.txt"]


# -- MLflow -----------------------------------------------------------------------------
def mlflow_store(log_dir: Path):
    """The client of ``<log_dir>/mlflow.db`` and its ``torchrl_saev`` experiment's runs."""
    from mlflow.tracking import MlflowClient

    client = MlflowClient(f"sqlite:///{log_dir / 'mlflow.db'}")
    experiment = client.get_experiment_by_name("torchrl_saev")
    return client, client.search_runs([experiment.experiment_id])


def smoke_run(tmp_path, *logger: str):
    """A 400-step smoke run with two testing scores, logging with ``logger``; its directory."""
    run_dir = tmp_path / "run"
    train(
        "+exp=smoke",
        f"run_dir={run_dir}",
        "total_steps=400",
        "eval.interval=200",
        "eval.steps=100",
        *logger,
        cwd=tmp_path,
    )
    return run_dir


def mlflow_scores(client, run) -> list[tuple[int, float]]:
    history = client.get_metric_history(run.info.run_id, "test/score")
    return [(m.step, m.value) for m in sorted(history, key=lambda m: m.timestamp)]


@pytest.mark.slow
def test_mlflow_records_the_scores_and_the_config_of_a_run(tmp_path):
    pytest.importorskip("mlflow", reason="the optional extra torchrl_saev[mlflow]")
    run_dir = smoke_run(tmp_path, "logger.backend=mlflow")
    client, (run,) = mlflow_store(run_dir / "logs")
    assert run.info.run_name == "run" and run.info.status == "FINISHED"
    assert [s for s, _ in csv_scores(run_dir)] == [200, 400]
    assert_same_scores(mlflow_scores(client, run), run_dir)
    assert run.data.params["game"] == "Pong" and run.data.params["total_steps"] == "400"
    assert "train/lr" in run.data.metrics


def test_a_resumed_run_logs_into_the_same_mlflow_run(tmp_path):
    pytest.importorskip("mlflow", reason="the optional extra torchrl_saev[mlflow]")
    first = cartpole_trainer(tmp_path, "logger.backend=mlflow")
    first.logger = first._make_logger()
    first._record([result(200, 1.0)])
    first.step, first.next_eval = 200, 400
    first.save()
    first._record([result(400, 2.0)])  # then killed: the checkpoint is at 200
    # a changed total_steps: MLflow refuses to change a logged parameter
    second = cartpole_trainer(tmp_path, "logger.backend=mlflow", "total_steps=999")
    second.resume(tmp_path)
    second.logger = second._make_logger()
    second._record([result(400, 3.0)])
    second.logger.close()
    client, (run,) = mlflow_store(tmp_path / "logs")
    assert run.info.run_name == tmp_path.name and run.info.status == "FINISHED"
    # MLflow keeps the point logged after the checkpoint; the resumed one follows it
    assert mlflow_scores(client, run) == [(200, 1.0), (400, 2.0), (400, 3.0)]
    assert_same_scores(last_per_step(mlflow_scores(client, run)), tmp_path)
    assert run.data.params["total_steps"] == str(50_000_000)


def test_pretraining_logs_into_its_own_run_of_the_same_settings(tmp_path):
    pytest.importorskip("mlflow", reason="the optional extra torchrl_saev[mlflow]")
    overrides = [f"run_dir={tmp_path}", "pretrain=sl", "logger.backend=mlflow"]
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose("config", overrides=[*overrides, "logger.run_name=mine"])
    job = pretrain_job(cfg)
    assert job.logger == LoggerSettings(
        backend="mlflow", dir=str(tmp_path / "logs"), run_name="mine"
    )
    logger = make_pretrain_logger(job, None)
    logger.log_scalar("train/loss", 0.5, step=10)
    state = logger.state_dict()
    logger.close()
    make_pretrain_logger(job, state).close()  # a resume: no second run
    client, (run,) = mlflow_store(tmp_path / "logs")
    assert run.info.run_name == "mine-pretrain"
    assert run.data.params["pretrain.name"] == "sl"
    assert run.data.metrics == {"train/loss": 0.5}


# -- W&B --------------------------------------------------------------------------------
WANDB_BLOCK = 32 * 1024


def wandb_records(path: Path) -> Iterator:
    """The records of an offline run's ``run-<id>.wandb``. wandb 0.31 ships no Python
    reader of it (``wandb.sdk.internal.datastore`` is gone), so this reads its LevelDB log
    layout: a 7-byte header (``:W&B``, magic, version), then 32 KiB blocks of chunks, each
    a 7-byte header (CRC32C, length, type: 1 full, 2 first, 3 middle, 4 last) and its
    bytes; a block's tail shorter than a header is padding. Each record is a protobuf
    ``Record``."""
    from wandb.proto import wandb_internal_pb2

    data = path.read_bytes()
    assert data[:4] == b":W&B"[: len(data)], f"{path} is not a W&B transaction log"
    pos, parts = 7, []
    while pos + 7 <= len(data):
        if WANDB_BLOCK - pos % WANDB_BLOCK < 7:
            pos += WANDB_BLOCK - pos % WANDB_BLOCK
            continue
        length, kind = struct.unpack_from("<HB", data, pos + 4)
        if pos + 7 + length > len(data):  # a log still being written out
            return
        parts.append(data[pos + 7 : pos + 7 + length])
        pos += 7 + length
        if kind in (1, 4):
            record = wandb_internal_pb2.Record()
            record.ParseFromString(b"".join(parts))
            parts = []
            yield record


def wandb_runs(log_dir: Path) -> list[dict]:
    """Each offline run folder of ``<log_dir>/wandb``, oldest first: its run id and name,
    its ``test/score`` rows as ``(test/step, value)``, its config entries, whether it
    ended."""
    return [read_wandb_run(folder) for folder in sorted((log_dir / "wandb").glob("offline-run-*"))]


def read_wandb_run(folder: Path) -> dict:
    (path,) = folder.glob("run-*.wandb")
    run = {"scores": [], "config": {}, "ended": False}
    for record in wandb_records(path):
        kind = record.WhichOneof("record_type")
        if kind == "run":
            run.update(id=record.run.run_id, name=record.run.display_name)
        elif kind == "history":
            row = {
                i.key or "/".join(i.nested_key): json.loads(i.value_json)
                for i in record.history.item
            }
            if "test/score" in row:
                run["scores"].append((row["test/step"], row["test/score"]))
        elif kind == "config":
            run["config"].update({i.key: json.loads(i.value_json) for i in record.config.update})
        run["ended"] |= kind == "exit"
    return run


def finished_wandb_runs(log_dir: Path, count: int, timeout: float = 60.0) -> list[dict]:
    """:func:`wandb_runs` once ``count`` runs have ended, read in the process that
    finished them. wandb 0.31's ``finish()`` returns once its exit record is sent:
    wandb-core writes the run's transaction log out when it closes the run's stream,
    after a ``ServerInformFinishRequest`` that ``finish()`` publishes without waiting
    (``service_connection.inform_finish``); read at once, the log of a run just
    finished was empty about one time in two, on CI and here under pytest's output
    capture. After ``timeout`` seconds, the runs as they are."""
    deadline = time.monotonic() + timeout
    while True:
        runs = wandb_runs(log_dir)
        done = len(runs) == count and all(r["ended"] for r in runs)
        if done or time.monotonic() > deadline:
            return runs
        time.sleep(0.1)


@pytest.mark.slow
def test_wandb_offline_records_the_scores_and_the_config_of_a_run(tmp_path):
    pytest.importorskip("wandb", reason="the optional extra torchrl_saev[wandb]")
    run_dir = smoke_run(tmp_path, "logger.backend=wandb", "logger.mode=offline")
    (run,) = wandb_runs(run_dir / "logs")
    assert run["name"] == "run" and run["ended"]
    assert [s for s, _ in csv_scores(run_dir)] == [200, 400]
    assert_same_scores(run["scores"], run_dir)
    assert run["config"]["game"] == "Pong" and run["config"]["logger.mode"] == "offline"


def test_a_resumed_run_passes_its_wandb_run_id(tmp_path):
    pytest.importorskip("wandb", reason="the optional extra torchrl_saev[wandb]")
    offline = ("logger.backend=wandb", "logger.mode=offline")
    first = cartpole_trainer(tmp_path, *offline)
    first.logger = first._make_logger()
    first._record([result(200, 1.0)])
    first.step, first.next_eval = 200, 400
    first.save()
    first._record([result(400, 2.0)])  # then killed: the checkpoint is at 200
    first.logger.close()
    second = cartpole_trainer(tmp_path, *offline)
    second.resume(tmp_path)
    second.logger = second._make_logger()
    assert second.logger.experiment.id == first.logger.experiment.id
    assert second.logger.experiment.settings.resume == "must"
    second._record([result(400, 3.0)])
    second.logger.close()
    # offline, each part of the run is a folder of its own with the run's id
    before, after = finished_wandb_runs(tmp_path / "logs", 2)
    assert before["id"] == after["id"] == first.logger.experiment.id
    assert before["name"] == after["name"] == tmp_path.name
    assert before["scores"] == [(200, 1.0), (400, 2.0)] and after["scores"] == [(400, 3.0)]
    assert_same_scores(last_per_step(before["scores"] + after["scores"]), tmp_path)
    assert before["config"]["algo.name"] == "a3c" and "algo.name" not in after["config"]


@pytest.mark.parametrize("backend", ["wandb", "mlflow"])
def test_a_finished_training_ends_its_run_before_the_process_exits(tmp_path, backend):
    """The run is closed by ``train()`` itself: a W&B run's exit record and MLflow's
    FINISHED status do not wait for the exit hooks, which may not get to write them."""
    pytest.importorskip(backend, reason=f"the optional extra torchrl_saev[{backend}]")
    trainer = cartpole_trainer(
        tmp_path,
        f"logger.backend={backend}",
        "logger.mode=offline",
        "total_steps=40",
        "eval.interval=40",
        "eval.steps=20",
        "eval.at_start=false",
        "eval.background=false",
        "collector.num_actors=2",
        "collector.num_workers=1",
    )
    trainer.train()
    if backend == "wandb":
        (run,) = finished_wandb_runs(tmp_path / "logs", 1)
        assert run["ended"] and run["scores"] == [(40, trainer.last_score.score)]
    else:
        client, (run,) = mlflow_store(tmp_path / "logs")
        assert run.info.status == "FINISHED"
        assert mlflow_scores(client, run) == [(40, trainer.last_score.score)]
