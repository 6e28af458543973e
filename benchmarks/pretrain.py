"""Pre-training speed per variant against the network's compute floor, the testing score
of pre-trained policies playing alone, and the balance of the SAEV loss terms. Prints one
JSON object.

    python benchmarks/pretrain.py --updates 2000 --games 3 --threads 2
    python benchmarks/pretrain.py --sections terms --game Pong --threads 1

- ``updates_per_s``: :func:`torchrl_saev.pretraining.update_step` on minibatches drawn from
  the precomputed demonstration stacks (sampling, TensorDict plumbing, SAEVLoss, Adam).
- ``floor_updates_per_s``: the same network and loss terms in a tight loop on one fixed
  uint8 batch (forward, backward, Adam), i.e. the compute alone.
- ``stack_ms``: building a minibatch by gathering precomputed stacks vs rebuilding the
  stacks from single 84x84 frames (``AtariHumanDemos.frame_stacks``) per minibatch.
- ``testing_score``: [SL] and [SL+V+AE] pre-trained for ``--updates`` updates, then
  playing ``--games`` whole games (no episodic life) with sampled actions. For scale, on
  MsPacman: random play scores about 307, the human demonstrations average about 8,900.
- ``terms``: each ``--terms-option`` ([SL+V+AE] by default) trained for ``--updates``
  updates with each ``--reconstruction-reduction``, from the same initial weights and
  minibatches. The four weighted SAEV terms (supervised, value, reconstruction, L2),
  raw and as fractions of their sum, averaged over the first and the last ``--window``
  updates: whether one term swamps the others.

The speed and score sections use the configuration's reconstruction reduction (mean).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from torchrl.envs.utils import ExplorationType, set_exploration_type

import torchrl_saev.settings.packaged_conf  # noqa: F401  (registers the configs' schema)
from torchrl_saev import pretraining as pt
from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.data import AtariHumanDemos
from torchrl_saev.envs import make_atari_env
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives.saev import SAEVLoss
from torchrl_saev.pretrain import pretrain_job

CONF = str(Path(__file__).resolve().parent.parent / "conf")
VARIANTS = ("sl", "sl_v", "sl_v_ae", "ae")
SECTIONS = ("speed", "score", "terms")
TERMS = ("supervised", "value", "reconstruction", "l2")

# <repo>/../shared/atari_human_demo, where the project keeps the public demonstrations
SHARED_DEMOS = Path(__file__).resolve().parents[1].parent / "shared" / "atari_human_demo"


def config(variant: str, run_dir: str, updates: int, demo_root: str, game: str, *extra: str):
    overrides = [
        f"game={game}",
        f"pretrain={variant}",
        f"pretrain.updates={updates}",
        f"run_dir={run_dir}/{variant}",
        f"pretrain.cache_dir={run_dir}/cache",
        f"demos.root={demo_root}",
        "demos.download=false",
        "logger.backend=",
        "pretrain.log_interval=100000",
        "pretrain.checkpoint_interval=100000",
        *extra,
    ]
    with initialize_config_dir(config_dir=CONF, version_base=None):
        return pretrain_job(compose(config_name="config", overrides=overrides))


def rate(step, seconds: float, warmup: int = 3) -> float:
    for _ in range(warmup):
        step()
    count, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        step()
        count += 1
    return count / (time.perf_counter() - start)


def floor_rate(cfg, num_actions: int, seconds: float) -> float:
    """Forward + backward + Adam of the variant's terms on a fixed batch, no sampling."""
    trainer = pt.build_pretrainer(cfg, num_actions)
    network, decoder = trainer.modules.network, trainer.decoder
    p = cfg.settings
    size = cfg.input_size
    pixels = torch.randint(0, 256, (32, 4, size, size), dtype=torch.uint8)
    action = torch.randint(0, num_actions, (32,))
    target = torch.randn(32, 1)

    def step():
        hidden = network.trunk(pixels)
        loss = 0.0
        if p.supervised:
            loss = loss + torch.nn.functional.cross_entropy(network.fc2(hidden), action)
        if p.value:
            loss = loss + 0.5 * (target - network.fc3(hidden)).pow(2).mean()
        if p.reconstruction:
            squared = (decoder.module(hidden) - pixels.float() / 255).pow(2).flatten(1)
            if p.reconstruction_reduction == "mean":
                loss = loss + 0.5 * squared.mean(-1).mean()
            else:
                loss = loss + 0.5 * squared.sum(-1).mean()
        trainer.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        trainer.optimizer.step()

    return rate(step, seconds)


def term_balance(cfg, data, window: int) -> dict:
    """``pretrain.updates`` updates of ``cfg``'s option; its weighted loss terms, raw and as
    fractions of their sum, averaged over the first and the last ``window`` updates."""
    # the same initial weights and minibatches whatever the reduction, as pt.pretrain seeds
    torch.manual_seed(cfg.seed)
    trainer = pt.build_pretrainer(cfg, data.num_actions)
    sampler = pt.make_sampler(data.train, cfg.settings.batch_size)
    updates = cfg.settings.updates
    keys = [f"loss_{term}" for term in TERMS]
    history = torch.zeros(updates, len(TERMS))
    accuracy = torch.zeros(updates)
    start = time.perf_counter()
    for i in range(updates):
        out = pt.update_step(trainer, sampler.sample())
        history[i] = torch.stack([out[key] for key in keys])
        accuracy[i] = out["accuracy"]
    seconds = time.perf_counter() - start
    result = {"updates": updates, "updates_per_s": updates / seconds}
    for name, rows in (("start", slice(0, window)), ("end", slice(updates - window, updates))):
        raw = history[rows].mean(0)
        result[name] = {
            "raw": dict(zip(TERMS, raw.tolist(), strict=True)),
            "fraction": dict(zip(TERMS, (raw / raw.sum()).tolist(), strict=True)),
            "accuracy": float(accuracy[rows].mean()),
        }
    return result


def play(game: str, actor, games: int, seed: int, max_steps: int = 30_000) -> list[float]:
    """Whole games with sampled actions; a game cut at ``max_steps`` counts its running score."""
    env = make_atari_env(game, episodic_life=False, seed=seed)
    scores: list[float] = []
    steps = 0
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        td = env.reset()
        while len(scores) < games:
            last, td = env.step_and_maybe_reset(actor(td))
            steps += 1
            if bool(last["next", "game_over"].any()) or steps >= max_steps:
                scores.append(float(last["next", "episode_score"].reshape(-1)[0]))
                steps = 0
                td = env.reset()
    env.close()
    return scores


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=2000)
    parser.add_argument("--games", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=10.0, help="per speed measurement")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--game", default="MsPacman")
    parser.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument(
        "--terms-option",
        nargs="+",
        choices=("sl_v_ae", "sl_v_ae_code"),  # the options with all four terms
        default=["sl_v_ae"],
        help="pre-training options of the terms section (conf/pretrain)",
    )
    parser.add_argument(
        "--reconstruction-reduction",
        nargs="+",
        choices=("mean", "sum"),
        default=["sum", "mean"],
        help="reductions compared by the terms section",
    )
    parser.add_argument("--window", type=int, default=50, help="updates averaged (terms)")
    parser.add_argument(
        "--demo-root",
        default=os.environ.get("TORCHRL_SAEV_DEMO_ROOT", str(SHARED_DEMOS)),
    )
    args = parser.parse_args()
    if not 0 < args.window <= args.updates:
        parser.error(f"--window {args.window} must be in [1, --updates {args.updates}]")
    torch.set_num_threads(args.threads)
    result = {"game": args.game, "threads": args.threads, "batch_size": 32, "input_size": 88}
    with tempfile.TemporaryDirectory() as tmp:

        def cfg_of(variant: str, *extra: str):
            return config(variant, tmp, args.updates, args.demo_root, args.game, *extra)

        cfg = cfg_of("sl")
        start = time.perf_counter()
        data = pt.build_data(cfg)
        result["data_seconds"] = time.perf_counter() - start
        result["train_states"] = len(data.train)
        sampler = pt.make_sampler(data.train, 32)
        if "speed" in args.sections:
            result["stack_ms"] = {"precomputed_gather": 1000 / rate(sampler.sample, 2.0)}
            demos = AtariHumanDemos(
                args.game, root=args.demo_root, episodes=list(cfg.demos.episodes)
            )
            rows = len(demos.data)
            result["stack_ms"]["per_minibatch_frame_stacks"] = 1000 / rate(
                lambda: demos.frame_stacks(torch.randint(0, rows, (32,)), input_size=88), 2.0
            )
            result["variants"] = {}
            for variant in VARIANTS:
                vcfg = cfg_of(variant)
                trainer = pt.build_pretrainer(vcfg, data.num_actions)
                speed = rate(lambda t=trainer: pt.update_step(t, sampler.sample()), args.seconds)
                floor = floor_rate(vcfg, data.num_actions, args.seconds)
                result["variants"][variant] = {
                    "updates_per_s": speed,
                    "floor_updates_per_s": floor,
                    "fraction_of_floor": speed / floor,
                }
                print(variant, result["variants"][variant], file=sys.stderr, flush=True)
        if "score" in args.sections:
            result["testing_score"] = {"updates": args.updates, "games": args.games}
            for variant in ("sl", "sl_v_ae"):
                vcfg = cfg_of(variant)
                start = time.perf_counter()
                state = load_checkpoint(pt.run_pretraining(vcfg))
                seconds = time.perf_counter() - start
                modules = make_a3c_modules(state["num_actions"])
                modules.network.load_state_dict(state["network"])
                supervised = SAEVLoss(modules.actor, value_coeff=None, reconstruction_coeff=None)
                accuracy = pt.evaluate(
                    pt.Pretrainer(modules, None, supervised, None), data.train[:2048]
                )["accuracy"]
                scores = play(args.game, modules.actor, args.games, seed=0)
                result["testing_score"][variant] = {
                    "pretrain_seconds": seconds,
                    "train_accuracy_first_2048": accuracy,
                    "scores": scores,
                    "mean": sum(scores) / len(scores),
                }
        if "terms" in args.sections:
            result["terms"] = {"window": args.window}
            for option in args.terms_option:
                result["terms"][option] = {}
                for reduction in args.reconstruction_reduction:
                    vcfg = cfg_of(option, f"pretrain.reconstruction_reduction={reduction}")
                    balance = term_balance(vcfg, data, args.window)
                    result["terms"][option][reduction] = balance
                    print(option, reduction, balance, file=sys.stderr, flush=True)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
