"""``python -m torchrl_saev.train``: pre-train (optional), transfer, then A3C / A3CTB (+SIL).

Examples::

    python -m torchrl_saev.train +exp=mspacman             # the paper's best method
    python -m torchrl_saev.train +exp=pong pretrain=none algo=a3c   # the baseline
    python -m torchrl_saev.train +exp=smoke                # a tiny run
    python -m torchrl_saev.train resume=runs/2026-12-13/10-00-00_Pong_a3ctb
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf, open_dict

from torchrl_saev.checkpoint import load_checkpoint
from torchrl_saev.envs import resolve_game
from torchrl_saev.settings import check_settings
from torchrl_saev.training.resume import (
    flat_leaves,
    rebase_run_paths,
    record_resume,
    same_run_changes,
)
from torchrl_saev.training.run_dir import RunDir

log = logging.getLogger("torchrl_saev.train")

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


_ABSENT = object()


def _is_leaf(cfg: DictConfig, key: str) -> bool:
    node = OmegaConf.select(cfg, key, default=_ABSENT)
    return node is not _ABSENT and not OmegaConf.is_config(node)


def resumed_config(cfg: DictConfig, overrides: list[str]) -> DictConfig:
    """The stored config of ``cfg.resume``, with the command line's ``key=value``
    overrides of its values (e.g. a larger ``total_steps``) applied on top; group
    choices (``algo=...``) are those of the stored run. Overrides of the keys that
    define the run are refused (:class:`ResumeError`); the others are recorded in
    ``resume_history.yaml``. Paths inside the stored run directory are moved into
    ``cfg.resume``, so that a copied run writes into its own ``logs/``."""
    stored_path = RunDir(cfg.resume).config
    if not stored_path.is_file():
        raise FileNotFoundError(f"resume={cfg.resume}: {stored_path} does not exist")
    stored = rebase_run_paths(OmegaConf.load(stored_path), str(cfg.resume))
    plain = [o.lstrip("+") for o in overrides if "=" in o and not o.startswith(("~", "resume="))]
    leaves = [o for o in plain if _is_leaf(stored, o.split("=", 1)[0])]
    for ignored in sorted(set(plain) - set(leaves)):
        log.warning("resume: %s is not a value of the stored config and is ignored", ignored)
    merged = OmegaConf.merge(stored, OmegaConf.from_dotlist(leaves))
    with open_dict(merged):
        merged.resume = cfg.resume
        merged.run_dir = str(cfg.resume)
    changes = same_run_changes(flat_leaves(stored), flat_leaves(merged), str(cfg.resume), "stored")
    record_resume(cfg.resume, changes)
    return merged


def transfer_pretrained(cfg: DictConfig, modules) -> list[str]:
    """Pre-trains (or reuses a cached pre-training) and copies its layers into ``modules``."""
    if cfg.pretrain.name == "none":
        return []
    from torchrl_saev.pretrain import run_pretraining
    from torchrl_saev.transfer import TransferError, load_pretrained

    path = run_pretraining(cfg)
    checkpoint = load_checkpoint(path)
    game = resolve_game(cfg.game)
    if checkpoint.get("game") != game:
        raise TransferError(f"{path} was pre-trained on {checkpoint.get('game')}, not {game}")
    copied = load_pretrained(
        modules, checkpoint, mode=cfg.transfer.mode, normalize=cfg.transfer.normalize_fc2
    )
    log.info("transferred %s from %s", ", ".join(copied), path)
    return copied


def load_demonstrations(cfg: DictConfig, sil) -> int:
    """Puts the human demonstrations into the SIL memory, flagged ``is_demo``, with
    their rewards as the actors see them (clipped for plain A3C, shifted if set)."""
    from torchrl_saev.data import AtariHumanDemos
    from torchrl_saev.pretrain import demo_episodes
    from torchrl_saev.training.atari_parts import learner_reward

    demos = AtariHumanDemos(
        resolve_game(cfg.game),
        root=cfg.demos.root,
        download=cfg.demos.download,
        episodes=demo_episodes(cfg),
    )
    rows = demos.data.exclude("reward").set("reward", learner_reward(demos.data["reward"], cfg))
    added = sil.memory.add_demonstrations(rows, input_size=cfg.env.input_size)
    log.info("loaded %d demonstration transitions into the SIL memory", added)
    return added


def run(cfg: DictConfig):
    """Builds everything from ``cfg`` and trains; returns the final :class:`TestingScore`.

    Raises :class:`~torchrl_saev.settings.SettingsError` before any work if a setting
    cannot work."""
    check_settings(cfg)
    from torchrl_saev.training.atari_parts import build_modules, build_parts
    from torchrl_saev.training.global_network import GlobalNetwork
    from torchrl_saev.training.trainer import Trainer

    torch.manual_seed(cfg.seed)
    modules = build_modules(cfg)
    network = GlobalNetwork.from_config(modules.network.parameters(), cfg.optim)
    parts = build_parts(cfg, modules, network)
    trainer = Trainer(cfg, parts, network)
    if cfg.resume:
        trainer.resume(cfg.resume)
    else:
        parts.extra_state["transferred"] = transfer_pretrained(cfg, modules)
        # pre-training seeds and draws from the global RNG only when it is not cached:
        # re-seed so that a run does not depend on whether the cache was hit
        torch.manual_seed(cfg.seed + 1)
    if parts.sil is not None and cfg.algo.sil.load_demos and len(parts.sil.memory) == 0:
        load_demonstrations(cfg, parts.sil)  # a resumed run without a saved memory too
    return trainer.train()


@hydra.main(config_path="../conf", config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    if cfg.resume:
        cfg = resumed_config(cfg, list(HydraConfig.get().overrides.task))
    score = run(cfg)
    if score is not None:
        log.info("final testing score %.1f over %d games", score.score, score.games)


if __name__ == "__main__":
    main()
