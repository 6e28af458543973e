"""``python -m torchrl_saev.pretrain``: pre-training on the human demonstrations ([SL], [SL+V],
[SL+V+AE], [AE]) with :class:`~torchrl_saev.objectives.saev.SAEVLoss`.

Examples::

    python -m torchrl_saev.pretrain game=MsPacman pretrain=sl_v_ae
    python -m torchrl_saev.pretrain game=Pong pretrain=sl pretrain.holdout_episodes=[6]
    python -m torchrl_saev.pretrain resume=runs/2026-12-13/10-00-00_MsPacman_a3ctb

Adam (lr 5e-4, eps 1e-5, betas 0.9/0.999) for ``pretrain.updates`` minibatches of
``pretrain.batch_size`` states sampled uniformly (with replacement) from the
demonstrations, as in Table 2. The value head learns the demonstration return
``G`` in the space the A3C learner will use after transfer: with the
transformed Bellman operator (``algo.transformed``) ``G`` is built with the
paper's ``h``, and with clipped rewards (``algo.clip_rewards``, plain A3C) from
``sign(r)``, so fc3 predicts the quantity the learner's critic regresses to.

The run writes ``<run_dir>/pretrain/last.pt`` every ``pretrain.checkpoint_interval``
updates and at the end (rerunning with the same run directory, or ``resume=<dir>``,
continues from it with the optimizer and RNG states), logs through TorchRL's
loggers into ``<logger.dir>/pretrain``, and stores the final checkpoint in the
cache ``<cache_dir>/<game>_<name>_<hash>.pt`` that :func:`run_pretraining` reuses
for every run with the same pre-training configuration.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict, TensorDictBase
from torchrl.data import ReplayBuffer
from torchrl.data.replay_buffers import RandomSampler, TensorStorage
from torchrl.record.loggers import Logger, get_logger
from tqdm import tqdm

from torchrl_saev.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from torchrl_saev.envs.games import minimal_action_set, resolve_game
from torchrl_saev.functional import paper_value_transform, transformed_episode_return
from torchrl_saev.models import A3CModules, make_a3c_modules
from torchrl_saev.models.decoder import make_decoder
from torchrl_saev.objectives.saev import SAEVLoss
from torchrl_saev.settings import check_pretrain_settings, pretrain_problems, raise_problems
from torchrl_saev.training.atari_parts import learner_reward

log = logging.getLogger("torchrl_saev.pretrain")

#: Environment variable naming the cache root (pre-training checkpoints go to its ``pretrain/``).
CACHE_ENV = "TORCHRL_SAEV_CACHE"
#: ``pretrain.*`` entries that do not change the trained weights, left out of the cache key.
_NOT_HASHED = (
    "checkpoint",
    "cache_dir",
    "label",
    "log_interval",
    "eval_interval",
    "checkpoint_interval",
)
_EVAL_CHUNK = 256


# -- configuration -------------------------------------------------------------------------
def demo_episodes(cfg: DictConfig) -> list[int]:
    """The demonstration episode ids used: ``demos.episodes``, else the paper's for the game."""
    from torchrl_saev.data import PAPER_EPISODES

    if cfg.demos.episodes:
        return [int(e) for e in cfg.demos.episodes]
    game = resolve_game(cfg.game)
    if game not in PAPER_EPISODES:
        raise ValueError(
            f"the paper has no demonstrations for {game} (only {sorted(PAPER_EPISODES)}): "
            f"set demos.episodes=[...] to the ids of your own recordings' demo.db"
        )
    return list(PAPER_EPISODES[game])


def pretrain_key(cfg: DictConfig) -> dict[str, Any]:
    """Everything that determines the pre-trained weights (the cache key's content)."""
    settings = OmegaConf.to_container(cfg.pretrain, resolve=True)
    # only the autoencoder term reads it, so [SL]/[SL+V] caches from before it existed stay valid
    if not settings["reconstruction"]:
        settings.pop("reconstruction_reduction", None)
    key = {
        "game": resolve_game(cfg.game),
        "seed": int(cfg.seed),
        "episodes": demo_episodes(cfg),
        "input_size": int(cfg.env.input_size),
        "frame_stack": int(cfg.env.frame_stack),
        "pretrain": {k: v for k, v in settings.items() if k not in _NOT_HASHED},
    }
    if cfg.pretrain.value:  # only the value head's target depends on the learner's returns
        key["returns"] = {"gamma": float(cfg.loss.gamma), **return_space(cfg)}
    return key


def return_space(cfg: DictConfig) -> dict[str, bool]:
    """Whether the returns are h-transformed and built from clipped rewards (as the learner's)."""
    space = {
        "transformed": bool(cfg.algo.get("transformed", False)),
        "clip_rewards": bool(cfg.algo.get("clip_rewards", False)),
    }
    if cfg.loss.get("reward_shift"):  # only in the key when used, so old caches stay valid
        space["reward_shift"] = float(cfg.loss.reward_shift)
    return space


def cache_path(cfg: DictConfig) -> Path:
    """``<cache_dir>/<game>_<name>_<hash>.pt`` for this pre-training configuration."""
    root = cfg.pretrain.cache_dir
    if root is None:
        env = os.environ.get(CACHE_ENV)
        base = Path(env).expanduser() if env else Path.home() / ".cache" / "torchrl_saev"
        root = base / "pretrain"
    digest = hashlib.sha256(json.dumps(pretrain_key(cfg), sort_keys=True).encode()).hexdigest()
    return Path(root) / f"{resolve_game(cfg.game)}_{cfg.pretrain.name}_{digest[:16]}.pt"


def check_config(cfg: DictConfig) -> None:
    """The ``pretrain.*`` checks, for callers of :func:`pretrain` that bypass ``main``."""
    raise_problems(pretrain_problems(cfg))


# -- data ----------------------------------------------------------------------------------
@dataclass
class DemoData:
    """Training and held-out states: ``pixels`` uint8 ``[N, 4, S, S]``, ``action`` int64
    ``[N]``, ``return`` float32 ``[N, 1]``. ``holdout`` is ``None`` without held-out episodes."""

    train: TensorDict
    holdout: TensorDict | None
    num_actions: int


def demo_returns(demos, cfg: DictConfig) -> torch.Tensor:
    """``G`` per row, ``[N, 1]``, in the learner's space (see the module docstring)."""
    space = return_space(cfg)
    transform = paper_value_transform() if space["transformed"] else None
    gamma = float(cfg.loss.gamma)
    if not space["clip_rewards"] and not space.get("reward_shift"):
        return demos.returns(gamma, transform)
    # AtariHumanDemos.returns on the learner's rewards: segments end at a terminal and
    # at every non-decision row, so no return leaks across a life loss or between games
    rows = demos.data
    ends = rows["terminated"] | ~rows["mask"].unsqueeze(-1)
    return transformed_episode_return(
        learner_reward(rows["reward"], cfg), ends.clone(), gamma=gamma, value_transform=transform
    )


def build_data(cfg: DictConfig) -> DemoData:
    """Loads the demonstrations and builds every 4-frame stack once.

    Stacks are precomputed (14.5k x 4 x 88 x 88 uint8 = 450 MB for MsPacman)
    because building a minibatch is then a single gather; see
    ``benchmarks/pretrain.py`` for the comparison with per-minibatch stacking.
    """
    from torchrl_saev.data import AtariHumanDemos

    game = resolve_game(cfg.game)
    episodes = demo_episodes(cfg)
    holdout = [int(e) for e in cfg.pretrain.holdout_episodes]
    unknown = sorted(set(holdout) - set(episodes))
    if unknown:
        raise ValueError(
            f"pretrain.holdout_episodes {unknown} are not among the demonstration episodes "
            f"{episodes} (demos.episodes)"
        )
    if set(holdout) >= set(episodes):
        raise ValueError(f"pretrain.holdout_episodes {holdout} leaves no episode to train on")
    demos = AtariHumanDemos(
        game, root=cfg.demos.root, download=bool(cfg.demos.download), episodes=episodes
    )
    num_actions = len(minimal_action_set(game))
    rows = demos.data
    action = rows["action"]
    if int(action.max()) >= num_actions or int(action.min()) < 0:
        raise ValueError(
            f"demonstration actions span [{int(action.min())}, {int(action.max())}], "
            f"outside {game}'s {num_actions} minimal actions"
        )
    returns = demo_returns(demos, cfg)
    held = torch.isin(rows["episode"], torch.tensor(holdout, dtype=rows["episode"].dtype))
    decision = rows["mask"]  # the recorder's reset fill and post-terminal frames are no states

    def states(mask: torch.Tensor) -> TensorDict:
        idx = mask.nonzero().squeeze(-1)
        pixels = demos.frame_stacks(
            idx, input_size=int(cfg.env.input_size), frame_stack=int(cfg.env.frame_stack)
        )
        return TensorDict(
            {"pixels": torch.as_tensor(pixels), "action": action[idx], "return": returns[idx]},
            batch_size=[len(idx)],
        )

    if holdout and not bool((decision & held).any()):
        raise ValueError(
            f"pretrain.holdout_episodes {holdout}: none was loaded (skipped: {demos.skipped})"
        )
    return DemoData(
        states(decision & ~held), states(decision & held) if holdout else None, num_actions
    )


def make_sampler(train: TensorDict, batch_size: int) -> ReplayBuffer:
    """Uniform minibatches (with replacement) over the training states, drawn from the
    global torch RNG so that a checkpoint's RNG state resumes the same sequence."""
    return ReplayBuffer(
        storage=TensorStorage(train), sampler=RandomSampler(), batch_size=batch_size
    )


# -- model and one update ------------------------------------------------------------------
@dataclass
class Pretrainer:
    """The network being pre-trained, its decoder (``None`` without reconstruction), the loss
    and the Adam optimizer over the network's and the decoder's parameters."""

    modules: A3CModules
    decoder: Any
    loss: SAEVLoss
    optimizer: torch.optim.Optimizer


def build_pretrainer(cfg: DictConfig, num_actions: int) -> Pretrainer:
    p = cfg.pretrain
    modules = make_a3c_modules(
        num_actions, int(cfg.env.input_size), int(cfg.env.frame_stack), device=cfg.device
    )
    decoder = make_decoder(modules) if p.reconstruction else None
    loss = SAEVLoss(
        modules.actor,
        modules.critic,
        decoder,
        supervised_coeff=float(p.supervised_weight) if p.supervised else None,
        value_coeff=float(p.value_weight) if p.value else None,
        reconstruction_coeff=float(p.reconstruction_weight) if p.reconstruction else None,
        # a config stored before this key existed (resume=...) was trained with the sum
        reconstruction_reduction=str(p.get("reconstruction_reduction", "sum")),
        l2_coeff=float(p.l2),
    )
    params = list(modules.network.parameters())
    if decoder is not None:
        params += list(decoder.parameters())
    optimizer = torch.optim.Adam(
        params, lr=float(p.lr), eps=float(p.eps), betas=tuple(float(b) for b in p.betas)
    )
    return Pretrainer(modules, decoder, loss, optimizer)


def total_loss(out: TensorDictBase) -> torch.Tensor:
    return sum(value for key, value in out.items() if key.startswith("loss_"))


def update_step(trainer: Pretrainer, batch: TensorDictBase) -> TensorDict:
    """One Adam step on a minibatch; returns the detached loss terms, ``loss`` and ``accuracy``."""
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


# -- checkpoints ---------------------------------------------------------------------------
def pretrain_info(cfg: DictConfig) -> dict[str, Any]:
    """The checkpoint's ``"pretrain"`` entry; transfer reads which heads were trained."""
    p = cfg.pretrain
    return {
        "name": str(p.name),
        "label": p.label,
        "supervised": bool(p.supervised),
        "value": bool(p.value),
        "reconstruction": bool(p.reconstruction),
        "policy_trained": bool(p.supervised),
        "value_trained": bool(p.value),
        "updates": int(p.updates),
        "returns": return_space(cfg) if p.value else None,
    }


def checkpoint_state(
    cfg: DictConfig, trainer: Pretrainer, update: int, num_actions: int, logger: Logger | None
) -> dict[str, Any]:
    return {
        "network": trainer.modules.network.state_dict(),
        "decoder": None if trainer.decoder is None else trainer.decoder.module.state_dict(),
        "optimizer": trainer.optimizer.state_dict(),
        "update": update,
        "rng": torch.get_rng_state(),
        "logger": None if logger is None else logger.state_dict(),
        "config": OmegaConf.to_container(cfg, resolve=True),
        "key": pretrain_key(cfg),
        "game": resolve_game(cfg.game),
        "num_actions": num_actions,
        "input_size": int(cfg.env.input_size),
        "frame_stack": int(cfg.env.frame_stack),
        "pretrain": pretrain_info(cfg),
    }


def restore(trainer: Pretrainer, state: dict[str, Any]) -> int:
    """Loads a checkpoint's weights, optimizer and RNG state; returns its update count."""
    trainer.modules.network.load_state_dict(state["network"])
    if trainer.decoder is not None:
        trainer.decoder.module.load_state_dict(state["decoder"])
    trainer.optimizer.load_state_dict(state["optimizer"])
    torch.set_rng_state(state["rng"])
    return int(state["update"])


def run_dir_of(cfg: DictConfig) -> Path:
    return Path(cfg.resume) if cfg.get("resume") else Path(cfg.run_dir)


def progress_path(cfg: DictConfig) -> Path:
    """The run's resumable checkpoint: ``<run_dir>/pretrain/last.pt``."""
    return run_dir_of(cfg) / "pretrain" / "last.pt"


# -- the loop ------------------------------------------------------------------------------
def make_logger(cfg: DictConfig, state: dict | None) -> Logger | None:
    backend = cfg.logger.backend
    if not backend:
        return None
    return get_logger(
        backend, logger_name=str(cfg.logger.dir), experiment_name="pretrain", state_dict=state
    )


def log_scalars(logger: Logger | None, prefix: str, values: dict, step: int) -> None:
    if logger is None:
        return
    for key, value in values.items():
        logger.log_scalar(f"{prefix}/{key}", float(value), step=step)


def pretrain(cfg: DictConfig) -> Path:
    """Trains from scratch, or from ``<run_dir>/pretrain/last.pt`` when it matches
    ``cfg``; returns that checkpoint's path once ``pretrain.updates`` are done."""
    check_config(cfg)
    p = cfg.pretrain
    torch.manual_seed(int(cfg.seed))
    data = build_data(cfg)
    trainer = build_pretrainer(cfg, data.num_actions)
    path = progress_path(cfg)
    update, logger_state = 0, None
    if path.is_file():
        state = load_checkpoint(path)
        if state.get("key") != pretrain_key(cfg):
            raise ValueError(
                f"{path} was written by another pre-training configuration: "
                f"{state.get('key')} != {pretrain_key(cfg)}; use another run directory"
            )
        update, logger_state = restore(trainer, state), state.get("logger")
        log.info("resumed pre-training from %s at update %d", path, update)
    logger = make_logger(cfg, logger_state)
    sampler = make_sampler(data.train, int(p.batch_size))
    device = cfg.device
    log.info(
        "pre-training [%s] on %d states (%d held out), %d actions",
        p.name,
        len(data.train),
        0 if data.holdout is None else len(data.holdout),
        data.num_actions,
    )
    bar = tqdm(
        range(update + 1, int(p.updates) + 1),
        initial=update,
        total=int(p.updates),
        desc=f"pretrain {p.label or p.name}",
        dynamic_ncols=True,
    )
    for update in bar:
        out = update_step(trainer, sampler.sample().to(device))
        if update % int(p.log_interval) == 0 or update == int(p.updates):
            log_scalars(logger, "train", dict(out.items()), update)
            bar.set_postfix(
                loss=f"{float(out['loss']):.4g}",
                acc=f"{float(out.get('accuracy', float('nan'))):.3f}",
            )
        if data.holdout is not None and (
            update % int(p.eval_interval) == 0 or update == int(p.updates)
        ):
            held = evaluate(trainer, data.holdout, device)
            log_scalars(logger, "holdout", held, update)
            log.info(
                "update %d held-out: %s",
                update,
                ", ".join(f"{k} {v:.4g}" for k, v in sorted(held.items())),
            )
        if update % int(p.checkpoint_interval) == 0 or update == int(p.updates):
            save_checkpoint(checkpoint_state(cfg, trainer, update, data.num_actions, logger), path)
    bar.close()
    return path


def checkpoint_problem(path: Path, cfg: DictConfig, *, check_key: bool) -> str | None:
    """Why the pre-training checkpoint at ``path`` cannot be used for ``cfg``, or None.

    The file must load, be pre-trained on ``cfg``'s game and hold a ``"network"`` whose
    layers have the shapes of ``cfg``'s network; with ``check_key`` its stored ``"key"``
    must also be :func:`pretrain_key` of ``cfg`` (a cache file must be this configuration's,
    a user's ``pretrain.checkpoint`` may come from any pre-training).
    """
    try:
        state = load_checkpoint(path)
    except CheckpointError as err:
        return f"cannot be read ({err.__cause__ or err})"
    if not isinstance(state, dict):
        return f"holds a {type(state).__name__}, not a checkpoint dict"
    game = resolve_game(cfg.game)
    if state.get("game") != game:
        return f"was pre-trained on {state.get('game')!r}, not {game!r}"
    stored_key, key = state.get("key"), pretrain_key(cfg)
    if check_key and stored_key != key:
        if not isinstance(stored_key, dict):
            return f"is another configuration's (stored key {stored_key!r})"
        differ = sorted(k for k in {*stored_key, *key} if stored_key.get(k) != key.get(k))
        values = ", ".join(f"{k}: {stored_key.get(k)!r} != {key.get(k)!r}" for k in differ)
        return f"is another configuration's ({values})"
    network = state.get("network")
    if not isinstance(network, dict):
        return "has no 'network' weights"
    # a throw-away network for its shapes; forked RNG so checking leaves the seed's stream as is
    with torch.random.fork_rng(devices=[]):
        expected = make_a3c_modules(
            len(minimal_action_set(game)), int(cfg.env.input_size), int(cfg.env.frame_stack)
        ).network.state_dict()
    for name, tensor in expected.items():
        stored = network.get(name)
        if not isinstance(stored, torch.Tensor) or stored.shape != tensor.shape:
            found = tuple(stored.shape) if isinstance(stored, torch.Tensor) else "missing"
            return f"has network layer {name!r} {found}, expected {tuple(tensor.shape)}"
    return None


def run_pretraining(cfg: DictConfig) -> Path:
    """The pre-trained checkpoint for ``cfg``: ``pretrain.checkpoint`` when given, else the
    cached one of the same configuration, else a new pre-training stored in the cache.

    A cache file that does not pass :func:`checkpoint_problem` (torn, another
    configuration's or game's, other shapes) is pre-trained again with a warning naming
    it; a broken ``pretrain.checkpoint`` raises :class:`CheckpointError`, since it is
    the user's file.
    """
    if cfg.pretrain.get("checkpoint"):
        path = Path(cfg.pretrain.checkpoint).expanduser()
        if not path.is_file():
            raise FileNotFoundError(f"pretrain.checkpoint={path} does not exist")
        problem = checkpoint_problem(path, cfg, check_key=False)
        if problem is not None:
            raise CheckpointError(f"pretrain.checkpoint={path} {problem}")
        return path
    cached = cache_path(cfg)
    if cached.is_file():
        problem = checkpoint_problem(cached, cfg, check_key=True)
        if problem is None:
            log.info("reusing the cached pre-training %s", cached)
            return cached
        # save_checkpoint below replaces it atomically, so it stays until a good one exists
        warnings.warn(f"pre-training cache {cached} {problem}; pre-training again", stacklevel=2)
    final = load_checkpoint(pretrain(cfg))
    # the cache keeps what transfer needs, not the optimizer, RNG and logger of this run
    for key in ("optimizer", "rng", "logger"):
        final.pop(key)
    save_checkpoint(final, cached)
    log.info("pre-trained checkpoint cached at %s", cached)
    return cached


def resumed_config(cfg: DictConfig) -> DictConfig:
    """The configuration stored in ``<cfg.resume>/pretrain/last.pt``, to continue that run."""
    path = Path(cfg.resume) / "pretrain" / "last.pt"
    if not path.is_file():
        raise FileNotFoundError(f"resume={cfg.resume}: {path} does not exist")
    stored = OmegaConf.create(load_checkpoint(path)["config"])
    stored.resume = str(cfg.resume)
    stored.run_dir = str(cfg.resume)
    return stored


@hydra.main(config_path="../conf", config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    cfg = resumed_config(cfg) if cfg.resume else cfg
    check_pretrain_settings(cfg)
    print(run_pretraining(cfg))


if __name__ == "__main__":
    main()
