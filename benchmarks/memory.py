"""Footprint and speed of the SIL replay memory D at the paper's size.

Fills a :class:`~torchrl_saev.replay.SILMemory` with synthetic episodes of 88x88
frames until it holds ``--capacity`` transitions (10^6 in the paper), then
times sampling 512-transition minibatches, uniform and prioritized (one memory
after the other, the first freed before the second is built). Prints one JSON
object: resident memory before/after, storage bytes per transition, fill rate
and sampling rates.

    python benchmarks/memory.py                  # the paper's 10^6 (about 7.8 GB)
    python benchmarks/memory.py --capacity 20000 # a quick run
"""

from __future__ import annotations

import argparse
import gc
import json
import time

import torch
from tensordict import TensorDict

from torchrl_saev.functional import paper_value_transform
from torchrl_saev.replay import SILMemory


def rss_bytes(field: str = "VmRSS") -> int:
    """Resident memory of this process from /proc/self/status (``VmHWM`` = peak)."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(f"/proc/self/status has no {field}")


def synthetic_episodes(count: int, length: int, size: int, seed: int) -> list[TensorDict]:
    generator = torch.Generator().manual_seed(seed)
    episodes = []
    for _ in range(count):
        episodes.append(
            TensorDict(
                pixels=torch.randint(
                    256, (length, size, size), dtype=torch.uint8, generator=generator
                ),
                action=torch.randint(6, (length,), generator=generator),
                reward=(torch.rand(length, generator=generator) < 0.02).float(),
                terminated=torch.arange(length) == length - 1,
                batch_size=[length],
            )
        )
    return episodes


def storage_bytes(memory: SILMemory) -> int:
    stored = memory.storage.stored()  # the memory is full: every slot
    return sum(t.nbytes for t in stored.values(include_nested=True, leaves_only=True))


def bench(prioritized: bool, args: argparse.Namespace, episodes: list[TensorDict]) -> dict:
    rss_before = rss_bytes()
    memory = SILMemory(
        args.capacity,
        prioritized=prioritized,
        value_transform=paper_value_transform(),
        generator=torch.Generator().manual_seed(0),
    )
    start = time.perf_counter()
    added = 0
    while added < args.capacity:
        added += len(memory.add_episode(episodes[(added // args.episode_length) % len(episodes)]))
    fill_seconds = time.perf_counter() - start
    rss_filled = rss_bytes()
    memory.sample(args.batch_size)  # warm-up
    start = time.perf_counter()
    for _ in range(args.batches):
        batch = memory.sample(args.batch_size)
        if prioritized:
            memory.update_priority(
                batch["index"],
                batch["return"].view(-1).clamp_min(0),
                generation=batch["index_generation"],
            )
    sample_seconds = time.perf_counter() - start
    result = {
        "transitions": len(memory),
        "rss_before_gb": rss_before / 1e9,
        "rss_after_fill_gb": rss_filled / 1e9,
        "rss_after_sampling_gb": rss_bytes() / 1e9,
        "storage_gb": storage_bytes(memory) / 1e9,
        "bytes_per_transition": storage_bytes(memory) / args.capacity,
        "bytes_per_transition_over_frame": storage_bytes(memory)
        / args.capacity
        / (args.input_size**2),
        "fill_transitions_per_s": added / fill_seconds,
        "fill_seconds": fill_seconds,
        "batches_per_s": args.batches / sample_seconds,
        "stacks_per_s": args.batches * args.batch_size / sample_seconds,
        "sampling_includes_priority_update": prioritized,
    }
    del memory, batch
    gc.collect()
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--capacity", type=int, default=10**6)
    parser.add_argument("--episode-length", type=int, default=1000)
    parser.add_argument("--input-size", type=int, default=88)
    parser.add_argument("--batch-size", type=int, default=512)
    parser.add_argument("--batches", type=int, default=200)
    parser.add_argument("--modes", default="uniform,prioritized")
    args = parser.parse_args()
    torch.set_num_threads(1)
    # a few distinct episodes cycled: generating 10^6 random frames would dominate the fill time
    episodes = synthetic_episodes(4, args.episode_length, args.input_size, seed=0)
    report = {
        "capacity": args.capacity,
        "input_size": args.input_size,
        "episode_length": args.episode_length,
        "batch_size": args.batch_size,
        "rss_start_gb": rss_bytes() / 1e9,
    }
    for mode in args.modes.split(","):
        if mode not in ("uniform", "prioritized"):
            raise SystemExit(f"benchmarks/memory.py: unknown mode {mode!r}")
        report[mode] = bench(mode == "prioritized", args, episodes)
    report["rss_peak_gb"] = rss_bytes("VmHWM") / 1e9
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
