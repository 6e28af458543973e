"""The TorchRL logger of a run: ``logger.backend`` csv, tensorboard, wandb or mlflow.

Training and pre-training make theirs with :func:`make_logger`, from ``logger.*``
(:class:`LoggerSettings`) and the logger state kept in their checkpoint, so that a
resumed run goes on logging where it logged: the same CSV and TensorBoard folders, the
same W&B run, the same MLflow run. All four are TorchRL loggers
(``torchrl.record.loggers``): csv and tensorboard from its ``get_logger``, W&B its
``WandbLogger``, MLflow :class:`ResumableMLFlowLogger`, a subclass of its
``MLFlowLogger``. A backend whose package is missing is refused with the extra that
installs it (:func:`logger_problems`).
"""

from __future__ import annotations

import atexit
import importlib.util
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from torchrl.record.loggers import Logger, MLFlowLogger, WandbLogger, get_logger

from torchrl_saev.settings.errors import raise_problems
from torchrl_saev.training.resume import flat_leaves

log = logging.getLogger(__name__)

BACKENDS = ("csv", "tensorboard", "wandb", "mlflow")
WANDB_MODES = ("online", "offline")
#: the packages each backend imports; the extra of pyproject.toml of the same name has them
_PACKAGES = {"tensorboard": ("tensorboard",), "wandb": ("wandb",), "mlflow": ("mlflow",)}
#: what MLflow's SQL stores (the default sqlite one) import besides mlflow-skinny
_MLFLOW_SQL = ("sqlalchemy", "alembic")


@dataclass(frozen=True)
class LoggerSettings:
    """``logger.*`` of training and pre-training alike.

    ``backend`` one of :data:`BACKENDS` (``None``: no logger, where that is allowed);
    ``dir`` where it writes (``None``: the run directory's ``logs/``). For W&B and MLflow:
    ``project`` (W&B's project, MLflow's experiment), ``run_name`` (``None``: the run
    directory's name), W&B's ``mode`` (online or offline) and MLflow's ``tracking_uri``
    (``None``: ``sqlite:///<dir>/mlflow.db``, MLflow >= 3.10 refusing a folder).
    """

    backend: str | None = "csv"
    dir: str | None = None
    project: str = "torchrl_saev"
    run_name: str | None = None
    mode: str = "online"
    tracking_uri: str | None = None


def _needed_packages(settings: LoggerSettings) -> tuple[str, ...]:
    packages = _PACKAGES.get(settings.backend, ())
    uri = settings.tracking_uri
    if settings.backend == "mlflow" and (uri is None or uri.startswith("sqlite:")):
        packages += _MLFLOW_SQL
    return packages


def _missing_line(backend: str, missing: list[str]) -> str:
    names = " and ".join(missing)
    are = "package is" if len(missing) == 1 else "packages are"
    return (
        f"logger.backend={backend} needs {names}: the {names} {are} not installed; "
        f"pip install 'torchrl_saev[{backend}]' (or use logger.backend=csv)"
    )


def logger_problems(settings: LoggerSettings, *, optional: bool = False) -> list[str]:
    """Why ``settings`` cannot log, one line per key; ``optional``: a null backend turns
    the logger off (pre-training) instead of being a problem (training)."""
    backend = settings.backend
    if optional and not backend:
        return []
    if backend not in BACKENDS:
        allowed = ", ".join(BACKENDS[:-1]) + f" or {BACKENDS[-1]}"
        return [
            f"logger.backend={backend}: expected {allowed}"
            + (" (or null: no logger)" if optional else "")
        ]
    problems = []
    if settings.mode not in WANDB_MODES:
        problems.append(f"logger.mode={settings.mode}: expected {' or '.join(WANDB_MODES)}")
    # TorchRL imports them only when the first logger is made: check before any work
    missing = [p for p in _needed_packages(settings) if importlib.util.find_spec(p) is None]
    if missing:
        problems.append(_missing_line(backend, missing))
    return problems


def make_logger(
    settings: LoggerSettings,
    experiment: str,
    *,
    run_dir: str | Path,
    log_dir: str | Path,
    state: Mapping[str, Any] | None = None,
) -> Logger:
    """The logger of ``experiment`` (``"train"``, ``"pretrain"``) of the run in ``run_dir``,
    writing under ``log_dir``; ``state`` (the logger's ``state_dict()`` in a checkpoint)
    continues that logger. W&B and MLflow name the training's run ``logger.run_name``
    (default: the run directory's name) and the pre-training's ``<name>-pretrain``.
    Raises :class:`~torchrl_saev.settings.errors.SettingsError` for settings that cannot log."""
    raise_problems(logger_problems(settings))
    name = settings.run_name or Path(run_dir).resolve().name
    if experiment != "train":
        name = f"{name}-{experiment}"
    if settings.backend == "wandb":
        return _wandb_logger(settings, experiment, name, Path(log_dir), state)
    if settings.backend == "mlflow":
        return _mlflow_logger(settings, name, Path(log_dir), state)
    if state is not None:
        # TorchRL's state names its directory, absolute, and get_logger prefers it to
        # logger_name: a copied run would log into the original's logs/, and a new
        # logger.dir would be ignored
        state = {**state, "log_dir": str(log_dir), "exp_name": experiment}
    return get_logger(
        settings.backend, logger_name=str(log_dir), experiment_name=experiment, state_dict=state
    )


def _saved_id(state: Mapping[str, Any] | None, key: str) -> str | None:
    """The run id that ``state`` keeps under ``key``; none in a state of another backend."""
    return ((state or {}).get("local") or {}).get(key)


def _wandb_logger(
    settings: LoggerSettings,
    experiment: str,
    name: str,
    log_dir: Path,
    state: Mapping[str, Any] | None,
) -> WandbLogger:
    """TorchRL's ``WandbLogger`` in ``<log_dir>/wandb``; a saved run id is resumed with
    ``resume="must"``, as TorchRL's ``get_logger`` resumes it (built here since
    ``get_logger`` would take the run's name from the state)."""
    run_id = _saved_id(state, "id")
    logger = WandbLogger(
        exp_name=name,
        save_dir=str(log_dir),
        id=run_id,
        project=settings.project,
        mode=settings.mode,
        job_type=experiment,
        resume="must" if run_id else "allow",
        # pre-training then training in one process: the second wandb.init would
        # otherwise return the first's run
        reinit="create_new",
    )
    if run_id:
        logger.load_state_dict(state)
    return logger


def _mlflow_logger(
    settings: LoggerSettings, name: str, log_dir: Path, state: Mapping[str, Any] | None
) -> ResumableMLFlowLogger:
    """:class:`ResumableMLFlowLogger` on ``logger.tracking_uri``, by default a sqlite store
    ``<log_dir>/mlflow.db`` with the artifacts beside it."""
    uri, artifacts = settings.tracking_uri, None
    if uri is None:
        log_dir = log_dir.resolve()
        log_dir.mkdir(parents=True, exist_ok=True)
        uri = f"sqlite:///{log_dir / 'mlflow.db'}"
        artifacts = (log_dir / "mlflow-artifacts").as_uri()
    return ResumableMLFlowLogger(
        settings.project,
        uri,
        run_name=name,
        run_id=_saved_id(state, "run_id"),
        artifact_location=artifacts,
    )


class ResumableMLFlowLogger(MLFlowLogger):
    """TorchRL's ``MLFlowLogger`` logging into one MLflow run, which a resume reopens.

    It replaces TorchRL 0.15's because, observed with MLflow 3.18: its
    ``_create_experiment`` always calls ``mlflow.start_run(experiment_id=...)``, a new
    run, and its checkpoint state keeps only the experiment id, so a resumed run would
    log into a second MLflow run; ``get_logger("mlflow", ..., state_dict=...)`` raises
    ``NotImplementedError``; and ``get_logger("mlflow")`` builds a ``file:`` tracking URI,
    which MLflow >= 3.10 refuses (``MlflowException``: the filesystem tracking backend is
    in maintenance mode). This one keeps the run id in its state
    (``run_id``) and logs through an ``MlflowClient`` on that id rather than MLflow's
    process-wide active run: a pre-training and the training after it, in one process,
    each log into their own run (``mlflow.start_run`` refuses a second active run).
    It ends its run when closed or at exit, as ``mlflow.start_run`` does.
    """

    def __init__(
        self,
        exp_name: str,
        tracking_uri: str,
        *,
        run_name: str,
        run_id: str | None = None,
        artifact_location: str | None = None,
    ) -> None:
        from mlflow.tracking import MlflowClient

        # read by _create_experiment, which MLFlowLogger.__init__ calls
        self.client = MlflowClient(tracking_uri)
        self.run_name, self.run_id = run_name, run_id
        self.artifact_location = artifact_location
        super().__init__(exp_name, tracking_uri, artifact_location=artifact_location)

    def _create_experiment(self):
        self.id = self._experiment_id()
        run = self._reopened_run() if self.run_id else None
        if run is None:
            run = self.client.create_run(self.id, run_name=self.run_name)
        self.run_id = run.info.run_id
        atexit.register(self.shutdown)
        return run

    def _experiment_id(self) -> str:
        from mlflow.exceptions import MlflowException

        found = self.client.get_experiment_by_name(self.exp_name)
        if found is not None:
            return found.experiment_id
        try:
            return self.client.create_experiment(
                self.exp_name, artifact_location=self.artifact_location
            )
        except MlflowException:  # made meanwhile by another job on the same store
            return self.client.get_experiment_by_name(self.exp_name).experiment_id

    def _reopened_run(self):
        """The saved run, running again; ``None`` when this store does not have it."""
        from mlflow.exceptions import MlflowException

        try:
            run = self.client.get_run(self.run_id)
        except MlflowException:
            log.warning(
                "MLflow run %s is not in %s: logging into a new run", self.run_id, self.log_dir
            )
            return None
        self.client.update_run(self.run_id, status="RUNNING")
        return run

    def _checkpoint_state(self) -> dict[str, Any]:
        # not MLFlowLogger's "id", the experiment's: a resume with logger.backend=wandb
        # would take it for its run's id
        return {"run_id": self.run_id}

    def log_scalar(self, name: str, value: float, step: int | None = None) -> None:
        self.client.log_metric(self.run_id, name, float(value), step=step)

    # MLFlowLogger's goes through the process-wide active run: the base one calls log_scalar
    log_metrics = Logger.log_metrics

    def log_hparams(self, cfg: Mapping[str, Any]) -> None:
        """Logs ``cfg``'s entries as the run's parameters (their values as strings)."""
        from mlflow.entities import Param

        self.client.log_batch(self.run_id, params=[Param(k, str(v)) for k, v in cfg.items()])

    def shutdown(self, timeout: float | None = None) -> None:
        if self.is_alive:
            self.client.set_terminated(self.run_id)
        super().shutdown(timeout)


def log_hparams(logger: Logger, config: Mapping[str, Any]) -> None:
    """Logs a run's resolved ``config`` as flat ``a.b.c`` hyper-parameters, values other
    than numbers, strings and booleans as text: TensorBoard's ``add_hparams`` and MLflow's
    parameters take nothing else."""
    flat = flat_leaves(dict(config))
    logger.log_hparams(
        {k: v if isinstance(v, bool | int | float | str) else str(v) for k, v in flat.items()}
    )
