"""What ``eval.video`` costs a test: the same test played with and without the video.

Loads a checkpoint (a run directory or any ``.pt``, as ``python -m torchrl_saev.play``
does) into the paper's testing player (one env, batch 1, sampled actions) and plays the
same ``--steps`` test ``--repeats`` times each way, alternated, with the same seed: the
games are identical, so the difference is the recording and encoding of the first game.
Prints one JSON object: each play's seconds, the medians, their ratio, and the video's
frames and bytes.

    python benchmarks/video.py runs/<run dir> --steps 25000 --repeats 2
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import torch

from torchrl_saev.artefacts.game_video import GameVideo
from torchrl_saev.cli.checkpoint_network import load_checkpoint_network
from torchrl_saev.training.testing_score import GymTestingPlayer


def timed_test(loaded, steps: int, seed: int, video: GameVideo | None) -> tuple[float, float]:
    env = loaded.testing_env()
    player = GymTestingPlayer(env, loaded.network, seed)
    start = time.perf_counter()
    score = player.play(steps, video)
    if video is not None:
        video.close()
    seconds = time.perf_counter() - start
    env.close()
    return seconds, score.score


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint", help="a run directory or a checkpoint file")
    parser.add_argument("--steps", type=int, default=25_000, help="agent steps of the test")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--seed", type=int, default=10_000)
    parser.add_argument("--threads", type=int, default=1, help="the testing process's 1")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    loaded = load_checkpoint_network(args.checkpoint)
    plain, recorded, scores = [], [], set()
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            seconds, score = timed_test(loaded, args.steps, args.seed, None)
            plain.append(seconds)
            scores.add(score)
            video = GameVideo(Path(tmp) / f"v{i}.mp4")
            seconds, score = timed_test(loaded, args.steps, args.seed, video)
            recorded.append(seconds)
            scores.add(score)
        size = video.draft.stat().st_size
    result = {
        "checkpoint": str(loaded.path),
        "label": loaded.label,
        "game": loaded.game,
        "steps": args.steps,
        "testing_score": sorted(scores),  # one value: both ways played the same games
        "seconds_without_video": plain,
        "seconds_with_video": recorded,
        "median_without": statistics.median(plain),
        "median_with": statistics.median(recorded),
        "ratio_with_to_without": statistics.median(recorded) / statistics.median(plain),
        "video_frames": video.frames,
        "video_first_game_score": video.score,
        "video_bytes": size,
        "torch_threads": torch.get_num_threads(),
    }
    json.dump(result, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
