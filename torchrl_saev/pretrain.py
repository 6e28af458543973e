"""``python -m torchrl_saev.pretrain``: pre-training on the human demonstrations ([SL],
[SL+V], [SL+V+AE], [AE]); the work is done by :mod:`torchrl_saev.pretraining`.

Examples::

    python -m torchrl_saev.pretrain game=MsPacman pretrain=sl_v_ae
    python -m torchrl_saev.pretrain game=Pong pretrain=sl pretrain.holdout_episodes=[6]
    python -m torchrl_saev.pretrain resume=runs/2026-12-13/10-00-00_MsPacman_a3ctb

The run writes ``<run_dir>/pretrain/last.pt`` every ``pretrain.checkpoint_interval``
updates and at the end (rerunning with the same run directory, or ``resume=<dir>``,
continues from it with the optimizer and RNG states), logs through TorchRL's
loggers into ``<logger.dir>/pretrain``, and stores the final checkpoint in the
cache ``<cache_dir>/<game>_<name>_<hash>.pt`` that every run with the same
pre-training configuration reuses. It prints that path. Each start is recorded in
``<run_dir>/provenance.yaml`` (command, commit, machine), which publishing the network
(``python -m torchrl_saev.reporting.results_page publish``) reads. ``-v`` shows tracebacks
and the other libraries' start-up lines (:mod:`torchrl_saev.quiet`).
"""

from __future__ import annotations

import sys

import hydra
from omegaconf import DictConfig, OmegaConf

from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.artefacts.provenance import record_start
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.cli.errors import reported_errors, take_verbose_flag
from torchrl_saev.data import demo_episodes
from torchrl_saev.data.sources import canonical_source
from torchrl_saev.envs.games import resolve_game
from torchrl_saev.pretraining import DemoSource, PretrainJob, run_pretraining
from torchrl_saev.quiet import hide_library_lines
from torchrl_saev.settings.checks import check_pretrain_settings, run_dir_of
from torchrl_saev.settings.packaged_conf import CONFIG_PATH
from torchrl_saev.settings.schema import RunSettings
from torchrl_saev.settings.typed import typed_settings
from torchrl_saev.training.resume import ResumeError


def pretrain_job(cfg: DictConfig, settings: RunSettings | None = None) -> PretrainJob:
    """The pre-training ``cfg`` describes (its ``pretrain`` group is not ``none``);
    ``settings``: its typed tree, if the command made it already."""
    settings = settings or typed_settings(cfg)
    game = resolve_game(settings.game)
    demos = settings.demos
    return PretrainJob(
        demos=DemoSource(
            game=game,
            episodes=tuple(demo_episodes(game, demos.episodes)),
            root=demos.root,
            download=demos.download,
            verify=demos.verify,
            source=canonical_source(demos.source),
        ),
        settings=settings.pretrain,
        return_space=settings.return_space(),
        seed=settings.seed,
        input_size=settings.env.input_size,
        frame_stack=settings.env.frame_stack,
        device=settings.device,
        precision=settings.precision,
        run_dir=str(run_dir_of(cfg)),
        logger=settings.logger.logger_settings(),
        config=OmegaConf.to_container(cfg, resolve=True),
    )


def stored_pretrain_config(cfg: DictConfig) -> DictConfig:
    """The configuration stored in ``<cfg.resume>/pretrain/last.pt``, to continue that run."""
    path = RunDir(cfg.resume).pretrain_checkpoint
    if not path.is_file():
        raise ResumeError(f"resume={cfg.resume}: {path} does not exist")
    stored = OmegaConf.create(load_checkpoint(path)["config"])
    stored.resume = str(cfg.resume)
    stored.run_dir = str(cfg.resume)
    return stored


@hydra.main(config_path=CONFIG_PATH, config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    hide_library_lines()
    with reported_errors("pretrain"):
        cfg = stored_pretrain_config(cfg) if cfg.resume else cfg
        settings = check_pretrain_settings(cfg)
        # what publishing its network records: command, commit, machine
        record_start(RunDir(run_dir_of(cfg)).provenance)
        print(run_pretraining(pretrain_job(cfg, settings)))


if __name__ == "__main__":
    sys.argv[:] = take_verbose_flag(sys.argv)
    main()
