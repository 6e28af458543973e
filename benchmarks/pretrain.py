"""Pre-training speed per variant against the network's compute floor, and the testing score
of pre-trained policies playing MsPacman alone. Prints one JSON object.

    python benchmarks/pretrain.py --updates 2000 --games 3 --threads 2

- ``updates_per_s``: :func:`torchrl_saev.pretrain.update_step` on minibatches drawn from
  the precomputed demonstration stacks (sampling, TensorDict plumbing, SAEVLoss, Adam).
- ``floor_updates_per_s``: the same network and loss terms in a tight loop on one fixed
  uint8 batch (forward, backward, Adam), i.e. the compute alone.
- ``stack_ms``: building a minibatch by gathering precomputed stacks vs rebuilding the
  stacks from single 84x84 frames (``AtariHumanDemos.frame_stacks``) per minibatch.
- ``testing_score``: [SL] and [SL+V+AE] pre-trained for ``--updates`` updates, then
  playing ``--games`` whole games (no episodic life) with sampled actions. For scale:
  random play scores about 307, the human demonstrations average about 8,900.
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

from torchrl_saev import pretrain as pt
from torchrl_saev.checkpoint import load_checkpoint
from torchrl_saev.data import AtariHumanDemos
from torchrl_saev.envs import make_atari_env
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives.saev import SAEVLoss

CONF = str(Path(__file__).resolve().parent.parent / "conf")
VARIANTS = ("sl", "sl_v", "sl_v_ae", "ae")

# <repo>/../shared/atari_human_demo, where the project keeps the public demonstrations
SHARED_DEMOS = Path(__file__).resolve().parents[1].parent / "shared" / "atari_human_demo"


def config(variant: str, run_dir: str, updates: int, demo_root: str):
    overrides = [
        "game=MsPacman",
        f"pretrain={variant}",
        f"pretrain.updates={updates}",
        f"run_dir={run_dir}/{variant}",
        f"pretrain.cache_dir={run_dir}/cache",
        f"demos.root={demo_root}",
        "demos.download=false",
        "logger.backend=",
        "pretrain.log_interval=100000",
        "pretrain.checkpoint_interval=100000",
    ]
    with initialize_config_dir(config_dir=CONF, version_base=None):
        return compose(config_name="config", overrides=overrides)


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
    p = cfg.pretrain
    size = int(cfg.env.input_size)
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
            error = decoder.module(hidden) - pixels.float() / 255
            loss = loss + 0.5 * error.pow(2).flatten(1).sum(-1).mean()
        trainer.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        trainer.optimizer.step()

    return rate(step, seconds)


def play(actor, games: int, seed: int, max_steps: int = 30_000) -> list[float]:
    """Whole games with sampled actions; a game cut at ``max_steps`` counts its running score."""
    env = make_atari_env("MsPacman", episodic_life=False, seed=seed)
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
    parser.add_argument(
        "--demo-root",
        default=os.environ.get("TORCHRL_SAEV_DEMO_ROOT", str(SHARED_DEMOS)),
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    result = {"threads": args.threads, "batch_size": 32, "input_size": 88, "variants": {}}
    with tempfile.TemporaryDirectory() as tmp:
        cfg = config("sl", tmp, args.updates, args.demo_root)
        start = time.perf_counter()
        data = pt.build_data(cfg)
        result["data_seconds"] = time.perf_counter() - start
        result["train_states"] = len(data.train)
        sampler = pt.make_sampler(data.train, 32)
        result["stack_ms"] = {"precomputed_gather": 1000 / rate(sampler.sample, 2.0)}
        demos = AtariHumanDemos("MsPacman", root=args.demo_root, episodes=pt.demo_episodes(cfg))
        rows = len(demos.data)
        result["stack_ms"]["per_minibatch_frame_stacks"] = 1000 / rate(
            lambda: demos.frame_stacks(torch.randint(0, rows, (32,)), input_size=88), 2.0
        )
        for variant in VARIANTS:
            vcfg = config(variant, tmp, args.updates, args.demo_root)
            trainer = pt.build_pretrainer(vcfg, data.num_actions)
            speed = rate(lambda t=trainer: pt.update_step(t, sampler.sample()), args.seconds)
            floor = floor_rate(vcfg, data.num_actions, args.seconds)
            result["variants"][variant] = {
                "updates_per_s": speed,
                "floor_updates_per_s": floor,
                "fraction_of_floor": speed / floor,
            }
            print(variant, result["variants"][variant], file=sys.stderr, flush=True)
        result["testing_score"] = {"updates": args.updates, "games": args.games}
        for variant in ("sl", "sl_v_ae"):
            vcfg = config(variant, tmp, args.updates, args.demo_root)
            start = time.perf_counter()
            state = load_checkpoint(pt.run_pretraining(vcfg))
            seconds = time.perf_counter() - start
            modules = make_a3c_modules(state["num_actions"])
            modules.network.load_state_dict(state["network"])
            supervised = SAEVLoss(modules.actor, value=False, reconstruction=False)
            accuracy = pt.evaluate(
                pt.Pretrainer(modules, None, supervised, None), data.train[:2048]
            )["accuracy"]
            scores = play(modules.actor, args.games, seed=0)
            result["testing_score"][variant] = {
                "pretrain_seconds": seconds,
                "train_accuracy_first_2048": accuracy,
                "scores": scores,
                "mean": sum(scores) / len(scores),
            }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
