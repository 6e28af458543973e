"""The pre-training loop: Adam on :class:`~torchrl_saev.objectives.saev.SAEVLoss`
minibatches, held-out evaluation, TorchRL logging and resumable checkpoints.

Adam (lr 5e-4, eps 1e-5, betas 0.9/0.999) for ``updates`` minibatches of
``batch_size`` states sampled uniformly (with replacement) from the demonstrations,
as in Table 2. The value head learns the demonstration return ``G`` in the job's
return space, the one the A3C learner will use after transfer, so fc3 predicts the
quantity the learner's critic regresses to.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.record.loggers import Logger
from tqdm import tqdm

from torchrl_saev import loggers
from torchrl_saev.artefacts.checkpoint import load_checkpoint, restore_rng, rng_state
from torchrl_saev.artefacts.checkpoint_digest import save_with_digest
from torchrl_saev.models import A3CModules, make_a3c_modules
from torchrl_saev.models.decoder import make_decoder
from torchrl_saev.models.precision import precision_autocast
from torchrl_saev.objectives.common import total_loss
from torchrl_saev.objectives.saev import SAEVLoss
from torchrl_saev.pretraining.config import PretrainJob
from torchrl_saev.pretraining.curves import PretrainHistory, plot_pretraining
from torchrl_saev.pretraining.data import DemoData, build_data, make_sampler

log = logging.getLogger("torchrl_saev.pretrain")

_EVAL_CHUNK = 256


@dataclass
class Pretrainer:
    """The network being pre-trained, its decoder (``None`` without reconstruction), the loss,
    the Adam optimizer over the network's and the decoder's parameters, and the context
    the loss's forward runs in (:func:`~torchrl_saev.models.precision.precision_autocast`)."""

    modules: A3CModules
    decoder: Any
    loss: SAEVLoss
    optimizer: torch.optim.Optimizer
    autocast: Callable[[], AbstractContextManager] = contextlib.nullcontext


def build_pretrainer(job: PretrainJob, num_actions: int) -> Pretrainer:
    p = job.settings
    modules = make_a3c_modules(num_actions, job.input_size, job.frame_stack, device=job.device)
    decoder = make_decoder(modules) if p.reconstruction else None
    loss = SAEVLoss(
        modules.actor,
        modules.critic,
        decoder,
        supervised_coeff=p.supervised_weight if p.supervised else None,
        value_coeff=p.value_weight if p.value else None,
        reconstruction_coeff=p.reconstruction_weight if p.reconstruction else None,
        reconstruction_reduction=p.reconstruction_reduction,
        value_loss=p.value_loss,
        l2_coeff=p.l2,
    )
    params = list(modules.network.parameters())
    if decoder is not None:
        params += list(decoder.parameters())
    optimizer = torch.optim.Adam(params, lr=p.lr, eps=p.eps, betas=p.betas)
    return Pretrainer(
        modules, decoder, loss, optimizer, precision_autocast(job.precision, job.device)
    )


def update_step(trainer: Pretrainer, batch: TensorDictBase) -> TensorDict:
    """One Adam step on a minibatch; returns the detached loss terms, ``loss`` and ``accuracy``."""
    with trainer.autocast():
        out = trainer.loss(batch)
    loss = total_loss(out)
    trainer.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    trainer.optimizer.step()
    out["loss"] = loss
    return out.detach()


@torch.no_grad()
def evaluate(trainer: Pretrainer, data: TensorDict, device: torch.device | str = "cpu") -> dict:
    """Mean loss terms and accuracy over ``data`` (e.g. the held-out episodes)."""
    sums: dict[str, float] = {}
    for start in range(0, len(data), _EVAL_CHUNK):
        chunk = data[start : start + _EVAL_CHUNK].to(device)
        out = trainer.loss(chunk)
        out["loss"] = total_loss(out)
        for key, value in out.items():
            sums[key] = sums.get(key, 0.0) + float(value) * len(chunk)
    return {key: value / len(data) for key, value in sums.items()}


def pretrain_info(job: PretrainJob) -> dict[str, Any]:
    """The checkpoint's ``"pretrain"`` entry; transfer reads which heads were trained."""
    p = job.settings
    return {
        "name": p.name,
        "label": p.label,
        "supervised": p.supervised,
        "value": p.value,
        "reconstruction": p.reconstruction,
        "policy_trained": p.supervised,
        "value_trained": p.value,
        "updates": p.updates,
    }


def checkpoint_state(
    job: PretrainJob,
    trainer: Pretrainer,
    update: int,
    num_actions: int,
    logger: Logger | None,
    wall_time: float = 0.0,
) -> dict[str, Any]:
    """What ``last.pt`` holds (saved with the digest of its content,
    :func:`~torchrl_saev.artefacts.checkpoint_digest.save_with_digest`); ``wall_time``:
    seconds of pre-training so far, over resumes."""
    return {
        "network": trainer.modules.network.state_dict(),
        "decoder": None if trainer.decoder is None else trainer.decoder.module.state_dict(),
        "optimizer": trainer.optimizer.state_dict(),
        "update": update,
        "rng": rng_state(),
        "logger": None if logger is None else logger.state_dict(),
        "config": job.config,
        "key": job.key(),
        "game": job.game,
        "num_actions": num_actions,
        "input_size": job.input_size,
        "frame_stack": job.frame_stack,
        "pretrain": pretrain_info(job),
        "return_space": job.return_space.to_dict(),
        "wall_time": wall_time,
    }


def restore(trainer: Pretrainer, state: dict[str, Any]) -> int:
    """Loads a checkpoint's weights, optimizer and RNG state; returns its update count."""
    trainer.modules.network.load_state_dict(state["network"])
    if trainer.decoder is not None:
        trainer.decoder.module.load_state_dict(state["decoder"])
    trainer.optimizer.load_state_dict(state["optimizer"])
    restore_rng(state["rng"])
    return int(state["update"])


def make_logger(job: PretrainJob, state: dict | None) -> Logger | None:
    """The ``pretrain`` experiment's logger (none with a null ``logger.backend``),
    continuing the checkpoint's ``state``; a fresh one logs the config as hyper-parameters."""
    if not job.logger.backend:
        return None
    logger = loggers.make_logger(
        job.logger, "pretrain", run_dir=job.run_dir, log_dir=job.log_dir, state=state
    )
    if state is None:
        loggers.log_hparams(logger, job.config)
    return logger


def log_scalars(
    logger: Logger | None, history: PretrainHistory, prefix: str, values: dict, step: int
) -> None:
    history.add(prefix, values, step)
    if logger is None:
        return
    for key, value in values.items():
        logger.log_scalar(f"{prefix}/{key}", float(value), step=step)


def _resume(
    job: PretrainJob, trainer: Pretrainer
) -> tuple[int, dict | None, float, PretrainHistory]:
    """The update count, logger state, wall time and logged values of ``job``'s
    ``last.pt``, restored into ``trainer``; nothing done yet when there is none."""
    path = job.progress_path
    if not path.is_file():
        return 0, None, 0.0, PretrainHistory()
    state = load_checkpoint(path)
    if state.get("key") != job.key():
        raise ValueError(
            f"{path} was written by another pre-training configuration: "
            f"{state.get('key')} != {job.key()}; use another run directory"
        )
    update = restore(trainer, state)
    log.info("resumed pre-training from %s at update %d", path, update)
    # saved with the checkpoint: the values up to its update, none after
    history = PretrainHistory(state.get("history"))
    return update, state.get("logger"), float(state.get("wall_time", 0.0)), history


def _log_progress(
    job: PretrainJob,
    data: DemoData,
    trainer: Pretrainer,
    logger,
    history: PretrainHistory,
    bar,
    update: int,
    out,
) -> None:
    p = job.settings
    last = update == p.updates
    if update % p.log_interval == 0 or last:
        log_scalars(logger, history, "train", dict(out.items()), update)
        # shown with the bar's next throttled refresh, not at once: in a log file a line
        # per log interval would not be throttled
        bar.set_postfix(
            loss=f"{float(out['loss']):.4g}",
            acc=f"{float(out.get('accuracy', float('nan'))):.3f}",
            refresh=False,
        )
    if data.holdout is not None and (update % p.eval_interval == 0 or last):
        held = evaluate(trainer, data.holdout, job.device)
        log_scalars(logger, history, "holdout", held, update)
        log.info(
            "update %d held-out: %s",
            update,
            ", ".join(f"{k} {v:.4g}" for k, v in sorted(held.items())),
        )


def pretrain(job: PretrainJob) -> Path:
    """Trains from scratch, or from ``<run_dir>/pretrain/last.pt`` when it is this job's;
    returns that checkpoint's path once ``settings.updates`` are done."""
    p = job.settings
    torch.manual_seed(job.seed)
    data = build_data(job)
    trainer = build_pretrainer(job, data.num_actions)
    update, logger_state, wall_offset, history = _resume(job, trainer)
    started = time.time()
    logger = make_logger(job, logger_state)
    sampler = make_sampler(data.train, p.batch_size)
    log.info(
        "pre-training [%s] on %d states (%d held out), %d actions",
        p.name,
        len(data.train),
        0 if data.holdout is None else len(data.holdout),
        data.num_actions,
    )
    bar = tqdm(
        range(update + 1, p.updates + 1),
        initial=update,
        total=p.updates,
        desc=f"pretrain {p.label or p.name}",
        dynamic_ncols=True,
        mininterval=1.0 if sys.stderr.isatty() else 30.0,
    )
    for update in bar:
        out = update_step(trainer, sampler.sample().to(job.device))
        _log_progress(job, data, trainer, logger, history, bar, update, out)
        if update % p.checkpoint_interval == 0 or update == p.updates:
            wall = wall_offset + time.time() - started
            state = checkpoint_state(job, trainer, update, data.num_actions, logger, wall)
            state["history"] = history.state_dict()
            save_with_digest(state, job.progress_path)
            plot_pretraining(history, job.curves_path, title=f"pre-training {p.label or p.name}")
    bar.close()
    if logger is not None:
        # its W&B / MLflow run ends here, not when the training that follows in this
        # process exits
        logger.close()
    return job.progress_path
