"""The training loop: asynchronous actors, A3C and SIL learners, testing, checkpoints."""

from __future__ import annotations

import contextlib
import copy
import logging
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import torch
from tensordict import TensorDictBase
from torchrl.record.loggers import Logger
from torchrl.record.loggers.tensorboard import TensorboardLogger
from tqdm import tqdm

from torchrl_saev.artefacts.checkpoint import (
    load_checkpoint,
    remove_stale_temps,
    restore_rng,
    rng_state,
    save_checkpoint,
)
from torchrl_saev.artefacts.game_video import VideoLogging, takes_videos
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.loggers import log_hparams, make_logger
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.settings.errors import raise_problems
from torchrl_saev.training.a3c_learner import A3CLearner
from torchrl_saev.training.background_testing import TestRequest, TestResult, make_testing
from torchrl_saev.training.collector import EnvMaker, make_collector
from torchrl_saev.training.config import TrainerConfig
from torchrl_saev.training.head_start_probe import HeadStartProbe
from torchrl_saev.training.head_start_schedule import HeadStartSchedule
from torchrl_saev.training.optim import annealed_lr, set_lr
from torchrl_saev.training.resume import (
    ResumeError,
    flat_leaves,
    rewind_csv_logs,
    same_run_changes,
)
from torchrl_saev.training.shared_parameters import SharedParameters
from torchrl_saev.training.sil_learner import SILLearner
from torchrl_saev.training.testing_score import TestingScore, TorchRLTesting

log = logging.getLogger(__name__)


@dataclass
class TrainingParts:
    """What the trainer trains; ``torchrl_saev.train`` builds them from the config.

    ``make_env(num_envs=..., seed=...)`` must be picklable (the actors' processes
    call it). ``score_key``/``game_over_key`` name where the env reports the
    whole-game score and its end. ``testing`` builds the player of the testing
    score (picklable: it may run in its own process); by default ``make_env`` with
    one env and the actor (:class:`~torchrl_saev.training.testing_score.TorchRLTesting`).
    ``return_space`` is the learners' (stored in checkpoints; ``None`` when the parts
    do not say). ``extra_losses`` are added to ``loss_module`` on each A3C update;
    ``schedule`` (a :class:`~torchrl_saev.training.head_start_schedule.HeadStartSchedule`)
    sets the first steps' options before each batch; ``probe`` (a
    :class:`~torchrl_saev.training.head_start_probe.HeadStartProbe`) measures after it.
    """

    network: torch.nn.Module
    actor: torch.nn.Module
    loss_module: torch.nn.Module
    make_env: EnvMaker
    sil: SILLearner | None = None
    score_key: tuple = ("next", "episode_score")
    game_over_key: tuple = ("next", "game_over")
    testing: object | None = None
    return_space: ReturnSpace | None = None
    extra_state: dict = field(default_factory=dict)
    extra_losses: list[torch.nn.Module] = field(default_factory=list)
    schedule: HeadStartSchedule | None = None
    probe: HeadStartProbe | None = None

    def testing_spec(self, seed: int):
        if self.testing is not None:
            return self.testing
        return TorchRLTesting(self.make_env, 1, seed, self.score_key, self.game_over_key)


class Trainer:
    """Runs A3C / A3CTB (+SIL) on ``parts`` as ``config`` says.

    Counts agent steps (one env step = 4 frames); every ``eval.interval`` steps it
    writes a checkpoint atomically and starts the testing score of that step's
    weights on a separate env (in its own process with ``eval.background``), whose
    result is appended to ``scores.csv`` when it is done, then calls
    ``on_scores(run_dir)`` (``torchrl_saev.train`` redraws ``scores.png`` there).
    :meth:`resume` (a run directory) continues from the last checkpoint with the same
    step count, and
    plays that checkpoint's test again if its score had not been written (the scores
    of earlier tests are written before a checkpoint is), with ``scores.csv`` and
    the logger's files rewound to the checkpoint's step.
    """

    def __init__(
        self,
        config: TrainerConfig,
        parts: TrainingParts,
        shared: SharedParameters | None = None,
        *,
        on_scores: Callable[[RunDir], object] | None = None,
    ):
        # also here for callers that build a Trainer without torchrl_saev.train's checks
        raise_problems(config.problems())
        self.config = config
        self.parts = parts
        self.run_dir = RunDir(config.run_dir)
        self.device = torch.device(config.device)
        if shared is None:
            shared = SharedParameters.from_config(parts.network.parameters(), config.optim)
        self.shared = shared
        self.a3c = A3CLearner(
            parts.loss_module,
            shared,
            parts.extra_losses,
            precision=config.precision,
            device=self.device,
        )
        self.on_scores = on_scores
        self.step = 0
        self.next_eval = 0 if config.eval.at_start else config.eval.interval
        self.last_score: TestingScore | None = None
        self.start_time = time.time()
        self.wall_offset = 0.0
        self.train_scores: list[float] = []
        self.logger: Logger | None = None
        self._logger_state: dict | None = None
        self._video_logging: VideoLogging | None = None
        self._last_eval_step = -1
        # fixed here and stored: a resume with another total_steps keeps the schedule
        self.anneal_steps = config.optim.anneal_steps or config.total_steps
        self.testing = None
        self._resumed = False

    # -- state ---------------------------------------------------------------
    def state_dict(self) -> dict:
        with self.shared.lock:
            state = {
                "network": {k: v.clone() for k, v in self.parts.network.state_dict().items()},
                # state_dict() references the live RMSProp buffers: copy them here
                "optimizer": copy.deepcopy(self.shared.optimizer.state_dict()),
                "optimizer_kind": self.shared.optimizer_kind,
            }
        space = self.parts.return_space
        state.update(
            step=self.step,
            updates=self.shared.updates,
            next_eval=self.next_eval,
            anneal_steps=self.anneal_steps,
            wall_time=self.wall_time(),
            config=copy.deepcopy(self.config.config),
            return_space=None if space is None else space.to_dict(),
            rng=rng_state(),
            logger=self.logger.state_dict() if hasattr(self.logger, "state_dict") else None,
            extra=dict(self.parts.extra_state),
        )
        if self.parts.sil is not None:
            state["sil"] = self.parts.sil.counters()
        return state

    def save(self) -> None:
        """The SIL memory, then the checkpoint, each atomic; a crash between the two
        leaves a memory a few episodes newer than the checkpoint, which is harmless
        for a replay memory."""
        sil = self.parts.sil
        if sil is not None and self.config.keep_memory:
            sil.memory.save(self.run_dir.memory)
        save_checkpoint(self.state_dict(), self.run_dir.checkpoint)

    def resume(self, run_dir) -> None:
        """Continues from ``<run_dir>/checkpoints/last.pt`` (and its SIL memory)."""
        for folder in (RunDir(run_dir).path, RunDir(run_dir).checkpoint.parent):
            remove_stale_temps(folder)
        # on CPU: the RNG state must stay there; load_state_dict moves the rest
        state = load_checkpoint(RunDir(run_dir).checkpoint, map_location="cpu")
        # the two kinds' states have the same keys but not the same meaning (a mean
        # square from 0 vs from 1), so loading one into the other would go unnoticed;
        # checkpoints without the key predate RMSpropTF and used torch's RMSprop
        saved_kind = state.get("optimizer_kind", "torch")
        if saved_kind != self.shared.optimizer_kind:
            raise ResumeError(
                f"checkpoint {RunDir(run_dir).checkpoint} was trained with "
                f"optim.kind={saved_kind}; this run has optim.kind="
                f"{self.shared.optimizer_kind}: resume with optim.kind={saved_kind} "
                "or start a new run"
            )
        # the run directory's config.yaml was checked against the command line; the
        # checkpoint is what is loaded: a config.yaml from another run must not pass.
        # Keys an older checkpoint lacks are not compared
        saved = flat_leaves(state.get("config") or {})
        wanted = {k: v for k, v in flat_leaves(self.config.config).items() if k in saved}
        same_run_changes(saved, wanted, str(run_dir), f"checkpoint {RunDir(run_dir).checkpoint}")
        self.parts.network.load_state_dict(state["network"])
        self.shared.optimizer.load_state_dict(state["optimizer"])
        self.step, self.next_eval = int(state["step"]), int(state["next_eval"])
        self.shared.updates = int(state["updates"])
        # checkpoints before optim.anneal_steps annealed over the total_steps they began with
        self.anneal_steps = int(state.get("anneal_steps") or _started_total_steps(state))
        self.wall_offset = float(state["wall_time"])
        restore_rng(state["rng"])
        self.parts.extra_state.update(state.get("extra", {}))
        sil = self.parts.sil
        if sil is not None and "sil" in state:
            sil.load_counters(state["sil"])
            memory = RunDir(run_dir).memory
            if memory.exists():
                sil.memory.load(memory)
            elif self.config.keep_memory:
                log.warning("%s is missing: the SIL memory starts empty", memory)
        self.run_dir.truncate_scores(self.step)
        if self.config.logger.backend == "csv":
            # as scores.csv: rows after the checkpoint go, and the checkpoint's own
            # test rows too when its score is not in scores.csv (it is played again)
            rewind_csv_logs(self.logger_dir, self.step, self.step in self.run_dir.score_steps())
        self._resumed = True
        self._logger_state = state.get("logger")
        log.info("resumed %s at step %d", run_dir, self.step)

    @property
    def logger_dir(self) -> Path:
        """``logger.dir``, by default the run directory's ``logs/``."""
        configured = self.config.logger.dir
        return self.run_dir.logs if configured is None else Path(configured)

    def wall_time(self) -> float:
        return self.wall_offset + time.time() - self.start_time

    # -- pieces of the loop ----------------------------------------------------
    def _make_logger(self) -> Logger:
        """``logger.*``'s logger, continuing the checkpoint's (the same W&B or MLflow run);
        a fresh run logs its config as hyper-parameters."""
        logger = make_logger(
            self.config.logger,
            "train",
            run_dir=self.run_dir.path,
            log_dir=self.logger_dir,
            state=self._logger_state,
        )
        if not self._resumed:
            log_hparams(logger, self.config.config)
        elif isinstance(logger, TensorboardLogger):
            # TorchRL opens its SummaryWriter without purge_step: reopen it so that
            # TensorBoard drops the events logged after the checkpoint
            from torch.utils.tensorboard import SummaryWriter

            logger.experiment.close()
            logger.experiment = SummaryWriter(log_dir=logger.log_dir, purge_step=self.step + 1)
        return logger

    def _record(self, results: list[TestResult]) -> None:
        for result in results:
            step, score = result.request.step, result.score
            self.last_score = score
            self.run_dir.append_score(step, score.score, score.games, result.request.wall_time)
            self.logger.log_scalar("test/score", score.score, step=step)
            self.logger.log_scalar("test/games", score.games, step=step)
            self.logger.log_scalar("test/seconds", result.seconds, step=step)
            log.info(
                "step %d: testing score %.1f over %d games (%d steps in %.0f s, %.0f steps/s)",
                step,
                score.score,
                score.games,
                score.steps,
                result.seconds,
                score.steps / max(result.seconds, 1e-9),
            )
            if result.video is not None:
                log.info("step %d: video %s", step, result.video)
                if self._video_logging is not None:
                    self._video_logging.submit(result.video, step)
        if results and self.on_scores is not None:
            try:
                self.on_scores(self.run_dir)
            except Exception as err:  # a figure is not worth stopping the training for
                log.warning("on_scores(%s) failed: %r", self.run_dir.path, err)

    def _record_games(self, batch: TensorDictBase) -> None:
        over = batch[self.parts.game_over_key].reshape(-1)
        if over.any():
            self.train_scores.extend(batch[self.parts.score_key].reshape(-1)[over].tolist())

    def _log_training(self, metrics: TensorDictBase, lr: float, steps_per_s: float) -> None:
        values = {f"train/{k}": float(v) for k, v in metrics.items()}
        values.update({"train/lr": lr, "train/steps_per_s": steps_per_s})
        if self.train_scores:
            values["train/game_score"] = sum(self.train_scores) / len(self.train_scores)
            self.train_scores.clear()
        if self.parts.sil is not None:
            values.update(self.parts.sil.metrics())
        for name, value in values.items():
            self.logger.log_scalar(name, value, step=self.step)

    # -- the loop ----------------------------------------------------------------
    def train(self) -> TestingScore | None:
        """Trains until ``total_steps`` agent steps; returns the last testing score."""
        config = self.config
        self.run_dir.write_config(config.config)
        self.logger = self._make_logger()
        if config.eval.video and takes_videos(self.logger):
            self._video_logging = VideoLogging(self.logger)
        self.testing = make_testing(
            self.parts.testing_spec(config.seed + 10_000),
            self.parts.network,
            self.parts.actor,
            background=config.eval.background,
        )
        if self.parts.probe is not None:
            self.parts.probe.attach()
            if self._resumed:
                self.parts.probe.rewind(self.step)
        try:
            self._retest_checkpoint()
            if self.step < config.total_steps:
                self._train()
            self._record(self.testing.wait())
        finally:
            self.testing.close()
            if self._video_logging is not None:
                self._video_logging.join()
        # its W&B / MLflow run ends here, as finished, not in the exit hooks: W&B's
        # wrote no exit record in one CI run of a loaded machine (stop 36)
        self.logger.close()
        return self.last_score

    def _retest_checkpoint(self) -> None:
        # every checkpoint is written at a testing step: a resumed run whose test of
        # that step never reached scores.csv (killed while it played) plays it again
        if self._resumed and self.step not in self.run_dir.score_steps():
            self._submit_test()

    def _submit_test(self) -> None:
        video_run = self.run_dir.path if self.config.eval.video else None
        request = TestRequest(self.step, self.wall_time(), self.config.eval.steps, video_run)
        self.testing.submit(request, self.parts.network)
        self._last_eval_step = self.step

    def _train(self) -> None:
        config = self.config
        if self.step >= self.next_eval:
            self._evaluate_and_save()
        collector = make_collector(
            self.parts.make_env,
            self.parts.actor,
            num_actors=config.collector.num_actors,
            num_workers=config.collector.num_workers,
            t_max=config.collector.t_max,
            total_steps=config.total_steps - self.step,
            seed=config.seed + self.step,
            policy_device=config.collector.device,
        )
        probe = self.parts.probe
        self._set_step_options()  # before SIL's thread takes its first step
        if probe is not None:
            probe.after_batch(self.step, self.logger)
        sil = self.parts.sil
        if sil is not None:
            sil.begin()
        bar = tqdm(
            total=config.total_steps,
            initial=self.step,
            unit="step",
            dynamic_ncols=True,
            mininterval=1.0 if sys.stderr.isatty() else 30.0,
            desc=config.name,
        )
        next_log, window_start, window_steps = self.step, time.time(), 0
        try:
            for batch in collector:
                lr = self._set_step_options()
                metrics = self.a3c.update_batch(batch.to(self.device))
                if self.device.type != "cpu" or config.collector.device != "cpu":
                    collector.update_policy_weights_()
                if sil is not None:
                    sil.episodes.add_batch(batch)
                self._record_games(batch)
                self.step += batch.numel()
                window_steps += batch.numel()
                if sil is not None:
                    sil.after_a3c_update(batch.numel(), updates=batch.shape[:-1].numel())
                bar.update(batch.numel())
                if probe is not None:
                    probe.after_batch(self.step, self.logger)
                if self.step >= next_log:
                    rate = window_steps / max(time.time() - window_start, 1e-9)
                    self._log_training(metrics, lr, rate)
                    test = "-" if self.last_score is None else f"{self.last_score.score:.1f}"
                    bar.set_postfix(sps=f"{rate:.0f}", test=test, refresh=False)
                    next_log = self.step + config.logger.log_interval
                    window_start, window_steps = time.time(), 0
                self._record(self.testing.poll())
                if self.step >= self.next_eval:
                    self._evaluate_and_save()
                if self.step >= config.total_steps:
                    break
        finally:
            bar.close()
            try:
                if sil is not None:
                    sil.end()
            finally:
                collector.shutdown()
        if self._last_eval_step < self.step:
            self._evaluate_and_save()

    def _set_step_options(self) -> float:
        """The learning rate (annealed, scaled by the schedule) and the schedule's options
        of this step, set on the shared optimizer and learners; returns the rate."""
        optim = self.config.optim
        lr = annealed_lr(optim.lr, self.step, self.anneal_steps, optim.anneal_lr)
        schedule = self.parts.schedule
        if schedule is not None:
            lr = schedule.lr(lr, self.step)
            schedule.apply(self.step)
        set_lr(self.shared.optimizer, lr)
        return lr

    def _evaluate_and_save(self) -> None:
        # a resume re-plays only the checkpoint's own test: the earlier ones must be
        # in scores.csv before it is written, or a kill leaves a gap. A test takes far
        # less than an interval of training, so this rarely waits
        self._record(self.testing.wait())
        # the SIL thread waits while the weights are copied: the tested and the saved
        # policy are both that of this step
        with self.parts.sil.paused() if self.parts.sil is not None else contextlib.nullcontext():
            while self.next_eval <= self.step:
                self.next_eval += self.config.eval.interval
            self.save()
            self._submit_test()


def _started_total_steps(state: dict) -> int:
    """The ``total_steps`` of a checkpoint written before ``anneal_steps`` was stored:
    the one its run last annealed over."""
    config = state.get("config") or {}
    return int(config.get("total_steps") or state["step"] or 1)
