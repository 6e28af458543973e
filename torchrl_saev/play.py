"""``python -m torchrl_saev.play <run dir, checkpoint or published network> [--games 3]
[--video out.mp4] [--greedy]``

Plays whole games with a checkpoint's policy on the testing env (raw game scores, the
env settings it was trained with) and prints each game's score. A pre-training
checkpoint plays its policy head: the step-0 policy that a transfer starts from; a
published network's short name (``MsPacman_sl_v_ae_s0``) plays the study's.
``--video`` writes every game played into one mp4 of the raw RGB screens, headless (the
``video`` extra). Actions are sampled from the policy, as the paper's testing does;
``--greedy`` takes the most probable one.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import torch

from torchrl_saev.artefacts.game_video import GameVideo
from torchrl_saev.cli.checkpoint_network import load_checkpoint_network
from torchrl_saev.cli.errors import run_command
from torchrl_saev.demos import positive_int
from torchrl_saev.envs.atari import AtariFrames
from torchrl_saev.training.testing_score import choose_action

#: a game still going after 27,000 agent steps (108,000 frames, 30 minutes of play: the
#: usual Atari cap) is cut there, or a policy that never ends it would play forever
MAX_GAME_STEPS = 27_000


def play_games(
    env: AtariFrames,
    network: torch.nn.Module,
    games: int,
    *,
    seed: int = 0,
    greedy: bool = False,
    video: GameVideo | None = None,
    max_steps: int = MAX_GAME_STEPS,
) -> list[float]:
    """The scores of ``games`` whole games (lives lost included), each cut after
    ``max_steps`` agent steps, printed as they end; their screens go into ``video``."""
    generator = torch.Generator().manual_seed(seed)
    obs, info = env.reset(seed=seed)
    scores: list[float] = []
    steps = 0
    with torch.inference_mode():
        while len(scores) < games:
            if video is not None:
                video.add(env.screen())
            action = choose_action(network, obs["pixels"], generator, greedy)
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
            over = bool(info["game_over"][0])
            if over or steps >= max_steps:
                scores.append(float(info["episode_score"][0]))
                cut = "" if over else f" (cut at {max_steps} steps)"
                print(f"game {len(scores)}: {scores[-1]:g}{cut}", flush=True)
                if video is not None:
                    video.add(env.screen())
                if not over:  # the next game starts afresh, not where this one was cut
                    env.unwrapped.ale.reset_game()
                steps = 0
                obs, info = env.reset()
            elif terminated or truncated:
                obs, info = env.reset()
    return scores


def play(
    path: str | Path,
    games: int = 3,
    *,
    video: str | Path | None = None,
    greedy: bool = False,
    seed: int = 0,
) -> list[float]:
    """Plays ``games`` games with the policy of the checkpoint or run directory ``path``;
    with ``video``, writes them into that mp4."""
    loaded = load_checkpoint_network(path)
    env = loaded.testing_env()
    print(f"{loaded.game}: {loaded.label} ({loaded.path})", flush=True)
    recording = None
    if video is not None:
        video = Path(video)
        recording = GameVideo(video.with_name(video.stem + ".part.mp4"))
    try:
        scores = play_games(env, loaded.network, games, seed=seed, greedy=greedy, video=recording)
    finally:
        if recording is not None:
            recording.close()
        env.close()
    if recording is not None:
        print(f"video: {recording.finish(video)} ({recording.frames} frames)")
    print(f"mean over {len(scores)} games: {sum(scores) / len(scores):g}")
    return scores


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m torchrl_saev.play", description=__doc__.split("\n\n")[1]
    )
    parser.add_argument(
        "path",
        help="a run directory, a training or pre-training checkpoint (.pt), or a published "
        "network's short name (docs/results/pretrained/manifest.yaml)",
    )
    parser.add_argument(
        "--games", type=positive_int, default=3, help="whole games to play (default 3)"
    )
    parser.add_argument("--video", type=Path, help="write the games into this mp4")
    parser.add_argument(
        "--greedy", action="store_true", help="the most probable action, not a sampled one"
    )
    parser.add_argument("--seed", type=int, default=0, help="seeds the env and the sampled actions")
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)

    def work() -> int:
        play(args.path, args.games, video=args.video, greedy=args.greedy, seed=args.seed)
        return 0

    return run_command("play", work, verbose=args.verbose)


if __name__ == "__main__":
    sys.exit(main())
