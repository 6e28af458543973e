"""``python -m torchrl_saev.train``: pre-train (optional), transfer, then A3C / A3CTB (+SIL).

Examples::

    python -m torchrl_saev.train +exp=mspacman             # the paper's best method
    python -m torchrl_saev.train +exp=pong pretrain=none algo=a3c   # the baseline
    python -m torchrl_saev.train +exp=smoke                # a tiny run
    python -m torchrl_saev.train resume=runs/2026-12-13/10-00-00_Pong_a3ctb
    python -m torchrl_saev.train -v +exp=smoke             # tracebacks, libraries' start lines
"""

from __future__ import annotations

import logging
import sys
import traceback
from typing import TYPE_CHECKING

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf, open_dict

from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.artefacts.provenance import record_network, record_start
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.cli.errors import reported_errors, sigterm_as_exit, take_verbose_flag
from torchrl_saev.cli.launchers import launcher_problem
from torchrl_saev.envs import resolve_game
from torchrl_saev.pretrain import pretrain_job
from torchrl_saev.quiet import hide_library_lines
from torchrl_saev.reporting.curves import plot_run_scores
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.settings.checks import check_settings
from torchrl_saev.settings.packaged_conf import CONFIG_PATH, conf_dir
from torchrl_saev.settings.schema import RunSettings
from torchrl_saev.settings.typed import typed_settings
from torchrl_saev.training.atari_parts import AtariSetup
from torchrl_saev.training.config import ProbeConfig, TrainerConfig
from torchrl_saev.training.resume import (
    ResumeError,
    flat_leaves,
    rebase_run_paths,
    record_resume,
    same_run_changes,
)

if TYPE_CHECKING:  # the training modules load only when a run starts
    from torchrl_saev.data import AtariHumanDemos
    from torchrl_saev.training.head_start_probe import HeadStartProbe
    from torchrl_saev.training.shared_parameters import SharedParameters
    from torchrl_saev.training.trainer import TrainingParts

log = logging.getLogger("torchrl_saev.train")

CONF_DIR = conf_dir()


_ABSENT = object()


def _is_leaf(cfg: DictConfig, key: str) -> bool:
    node = OmegaConf.select(cfg, key, default=_ABSENT)
    return node is not _ABSENT and not OmegaConf.is_config(node)


def resume_train_config(cfg: DictConfig, overrides: list[str]) -> DictConfig:
    """The stored config of ``cfg.resume``, with the command line's ``key=value``
    overrides of its values (e.g. a larger ``total_steps``) applied on top; group
    choices (``algo=...``) are those of the stored run. Overrides of the keys that
    define the run are refused (:class:`ResumeError`); the others are recorded in
    ``resume_history.yaml``. Paths inside the stored run directory are moved into
    ``cfg.resume``, so that a copied run writes into its own ``logs/``."""
    run = RunDir(cfg.resume)
    if not run.config.is_file():
        raise ResumeError(f"resume={cfg.resume}: {run.config} does not exist")
    stored = OmegaConf.create(rebase_run_paths(run.read_config(), str(cfg.resume)))
    plain = [o.lstrip("+") for o in overrides if "=" in o and not o.startswith(("~", "resume="))]
    leaves = [o for o in plain if _is_leaf(stored, o.split("=", 1)[0])]
    for ignored in sorted(set(plain) - set(leaves)):
        log.warning("resume: %s is not a value of the stored config and is ignored", ignored)
    merged = OmegaConf.merge(stored, OmegaConf.from_dotlist(leaves))
    with open_dict(merged):
        merged.resume = cfg.resume
        merged.run_dir = str(cfg.resume)
    changes = same_run_changes(
        flat_leaves(_plain(stored)), flat_leaves(_plain(merged)), str(cfg.resume), "stored"
    )
    record_resume(cfg.resume, changes)
    return merged


def _plain(cfg: DictConfig) -> dict:
    return OmegaConf.to_container(cfg, resolve=True)


def trainer_config(cfg: DictConfig, settings: RunSettings | None = None) -> TrainerConfig:
    """The training loop's settings in ``cfg`` (``settings``: its typed tree, if made
    already), with ``cfg`` itself as the run's config."""
    s = settings or typed_settings(cfg)
    return TrainerConfig(
        run_dir=s.run_dir,
        total_steps=s.total_steps,
        seed=s.seed,
        device=s.device,
        precision=s.precision,
        name=f"{s.game} {s.algo.name}",
        collector=s.collector,
        eval=s.eval,
        logger=s.logger,
        optim=s.optim,
        keep_memory=s.checkpoint.keep_memory,
        config=OmegaConf.to_container(cfg, resolve=True),
    )


def atari_setup(settings: RunSettings) -> AtariSetup:
    """What the Atari parts of a run with these ``settings`` are built from."""
    return AtariSetup(
        game=resolve_game(settings.game),
        return_space=settings.return_space(),
        env=settings.env,
        loss=settings.loss,
        sil=settings.sil,
        eval=settings.eval,
        optim=settings.optim,
        # options beyond the paper; absent from configs stored before them: off
        head_start=settings.transfer,
        seed=settings.seed,
        device=settings.device,
        actor_device=settings.collector.device,
        precision=settings.precision,
    )


def transfer_pretrained(
    cfg: DictConfig, settings: RunSettings, modules, space: ReturnSpace
) -> list[str]:
    """Pre-trains (or reuses a cached pre-training) and copies its layers into ``modules``."""
    if not settings.pretraining:
        return []
    from torchrl_saev.pretraining import run_pretraining
    from torchrl_saev.pretraining.published import network_record
    from torchrl_saev.pretraining.transfer import TransferError, load_pretrained

    path = run_pretraining(pretrain_job(cfg, settings))
    checkpoint = load_checkpoint(path)
    game = resolve_game(cfg.game)
    if checkpoint.get("game") != game:
        raise TransferError(f"{path} was pre-trained on {checkpoint.get('game')}, not {game}")
    try:
        copied = load_pretrained(
            modules,
            checkpoint,
            mode=cfg.transfer.mode,
            normalize=cfg.transfer.normalize_fc2,
            return_space=space,
        )
    except TransferError as err:
        raise TransferError(f"{path}: {err}") from None
    log.info("transferred %s from %s", ", ".join(copied), path)
    record_network(RunDir(cfg.run_dir).provenance, network_record(path))
    return copied


def game_demonstrations(cfg: DictConfig) -> AtariHumanDemos:
    """The game's human demonstrations from ``cfg.demos``."""
    from torchrl_saev.data import demo_episodes
    from torchrl_saev.data.sources import load_demo_source

    game = resolve_game(cfg.game)
    return load_demo_source(
        cfg.demos.get("source"),  # absent from configs stored before it
        game,
        root=cfg.demos.root,
        download=cfg.demos.download,
        verify=bool(cfg.demos.get("verify", True)),  # absent from configs stored before it
        episodes=demo_episodes(game, cfg.demos.episodes),
    )


def load_demonstrations(cfg: DictConfig, sil, space: ReturnSpace) -> int:
    """Puts the human demonstrations into the SIL memory, flagged ``is_demo``, with
    their rewards as the actors see them (clipped for plain A3C, shifted if set)."""
    demos = game_demonstrations(cfg)
    rows = demos.data.exclude("reward").set("reward", space.reward(demos.data["reward"]))
    added = sil.memory.add_demonstrations(rows, input_size=cfg.env.input_size)
    log.info("loaded %d demonstration transitions into the SIL memory", added)
    return added


def run(cfg: DictConfig):
    """Builds everything from ``cfg`` and trains; returns the final :class:`TestingScore`.

    Raises :class:`~torchrl_saev.settings.errors.SettingsError` before any work if a setting
    cannot work."""
    settings = check_settings(cfg)
    record_start(RunDir(cfg.run_dir).provenance)
    from torchrl_saev.training.atari_parts import build_modules, build_parts
    from torchrl_saev.training.shared_parameters import SharedParameters
    from torchrl_saev.training.trainer import Trainer

    torch.manual_seed(cfg.seed)
    setup = atari_setup(settings)
    config = trainer_config(cfg, settings)
    modules = build_modules(setup)
    shared = SharedParameters.from_config(modules.network.parameters(), config.optim)
    parts = build_parts(setup, modules, shared)
    trainer = Trainer(config, parts, shared, on_scores=plot_run_scores)
    if cfg.resume:
        trainer.resume(cfg.resume)
    else:
        parts.extra_state["transferred"] = transfer_pretrained(
            cfg, settings, modules, setup.return_space
        )
        # pre-training seeds and draws from the global RNG only when it is not cached:
        # re-seed so that a run does not depend on whether the cache was hit
        torch.manual_seed(cfg.seed + 1)
    hold_transferred_policy(parts)
    if parts.sil is not None and setup.sil.load_demos and len(parts.sil.memory) == 0:
        # a resumed run without a saved memory too
        load_demonstrations(cfg, parts.sil, setup.return_space)
    if setup.head_start.probe.interval:
        parts.probe = head_start_probe(cfg, parts, shared, setup.head_start.probe)
    return trainer.train()


def hold_transferred_policy(parts: TrainingParts) -> None:
    """Gives each :class:`~torchrl_saev.objectives.TransferKLLoss` its reference: the
    policy as transferred, kept in the checkpoints so that a resumed run holds the same;
    and an adapted coefficient (``transfer.kl_target``) continues where it was."""
    for loss in parts.extra_losses:
        state = parts.extra_state.get("transfer_reference")
        if state is None:
            loss.set_reference()
            parts.extra_state["transfer_reference"] = loss.reference_state()
        else:
            loss.set_reference(state)
        if loss.kl_target is not None:
            adapted = parts.extra_state.get("transfer_kl_coeff")
            if adapted is not None:
                loss.kl_coeff = float(adapted)
            # the buffer itself: each checkpoint stores its value then
            parts.extra_state["transfer_kl_coeff"] = loss.kl_coeff


def head_start_probe(
    cfg: DictConfig, parts: TrainingParts, shared: SharedParameters, probe: ProbeConfig
) -> HeadStartProbe:
    """The ``transfer.probe`` on ``probe.states`` demonstration states spread evenly over
    the game's demonstrations; the policy it compares with is that of its first row (the
    transferred one when the run probes from its start), kept in the checkpoints."""
    from tensordict import TensorDict

    from torchrl_saev.training.head_start_probe import HeadStartProbe

    demos = game_demonstrations(cfg)
    index = torch.linspace(0, len(demos.data) - 1, probe.states).long()
    pixels = demos.frame_stacks(index, input_size=cfg.env.input_size)
    states = TensorDict({"pixels": pixels, "action": demos.data["action"][index]}, [len(index)])
    names = [n for n, p in parts.network.named_parameters() if p.requires_grad]
    made = HeadStartProbe(
        parts.network,
        shared,
        names,
        states.to(cfg.device),
        RunDir(cfg.run_dir).head_start,
        probe.interval,
        reference_logp=parts.extra_state.get("probe_reference_logp"),
        updates=probe.updates,
    )
    parts.extra_state["probe_reference_logp"] = made.reference_logp
    return made


def resolve_auto_resume(cfg: DictConfig) -> DictConfig:
    """``resume=auto``: continue ``run_dir`` when it holds a checkpoint, else start there.

    The same command started again (a SLURM requeue after preemption or a time limit, or
    a relaunch after a kill) then continues each job from its last checkpoint, provided
    the job's run directory is the same each time (``hydra.sweep.dir`` fixed)."""
    if cfg.resume != "auto":
        return cfg
    cfg = cfg.copy()
    found = RunDir(cfg.run_dir).checkpoint.is_file()
    with open_dict(cfg):
        cfg.resume = str(cfg.run_dir) if found else None
    log.info("resume=auto: %s %s", "continuing" if found else "starting", cfg.run_dir)
    return cfg


@hydra.main(config_path=CONFIG_PATH, config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    hide_library_lines()
    with reported_errors("train"), sigterm_as_exit():
        _train(cfg)


def _train(cfg: DictConfig) -> None:
    run_dir = RunDir(cfg.resume if cfg.resume not in (None, "auto") else cfg.run_dir)
    run_dir.failure.unlink(missing_ok=True)  # this start is the run's state now
    try:
        cfg = resolve_auto_resume(cfg)
        if cfg.resume:
            cfg = resume_train_config(cfg, list(HydraConfig.get().overrides.task))
        score = run(cfg)
    except Exception:
        # `report --status` tells a failed job from a running or killed one by it
        try:
            run_dir.record_failure(traceback.format_exc())
        except OSError as err:  # e.g. the unwritable run_dir the error is about
            log.warning("could not write %s: %s", run_dir.failure, err)
        raise
    if score is not None:
        log.info("final testing score %.1f over %d games", score.score, score.games)


if __name__ == "__main__":
    sys.argv[:] = take_verbose_flag(sys.argv)
    problem = launcher_problem(sys.argv[1:])
    if problem:
        sys.exit(f"torchrl_saev.train: {problem}")
    main()
