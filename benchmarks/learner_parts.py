"""Where one A3C learner update's time goes, on the 88x88 network; prints one JSON object.

Each quantity is timed in interleaved blocks (the machine's load drifts) and reported as the
fastest block's mean and the median block's, in ms per update of a 20-step segment:

- ``parts``: the network's forward+backward into ``.grad`` (the floor ``throughput.py``
  computes) and by ``torch.autograd.grad`` (as the learner does), the network's forward
  alone, ``TBA3CLoss``'s forward, its forward and ``autograd.grad``, and the whole
  ``A3CLearner.update`` (plus the clipping and the compiled RMSProp step);
- ``step``: the clipping and the step alone, with warm caches and after touching 64 MB
  (cold): the eager ``clip_by_global_norm_`` then the compiled step (what
  ``SharedParameters`` runs), torch's ``clip_grad_norm_`` then the compiled step, and both
  compiled as one graph (not used: ``CompiledStep``'s docstring);
- ``threads``: learner samples/s of one learner on two intra-op threads (as the trainer runs
  it) against two learner threads with one intra-op thread each, each on its own copy of the
  network synchronised from the global one before its segment and stepping the shared
  RMSProp under the lock (the authors' A3C structure; not what the trainer does).

Usage: ``python benchmarks/learner_parts.py [--threads 1] [--blocks 8]``
"""

from __future__ import annotations

import argparse
import json
import statistics
import threading
import time
from collections.abc import Callable

import throughput  # benchmarks/ is on sys.path: it is this script's directory
import torch

from torchrl_saev.compiled import CompiledFunction
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives import TBA3CLoss
from torchrl_saev.objectives.common import total_loss
from torchrl_saev.training.a3c_learner import A3CLearner
from torchrl_saev.training.optim import clip_by_global_norm_, make_optimizer
from torchrl_saev.training.shared_parameters import SharedParameters

CLIP = 0.5


def timed(
    fns: dict[str, Callable[[], object]],
    blocks: int,
    calls: int,
    before: Callable[[], object] | None = None,
) -> dict:
    """ms per call of each function: the fastest and the median of ``blocks`` blocks;
    ``before`` runs untimed ahead of every call."""
    for fn in fns.values():
        for _ in range(3):  # warm-up (and compilation)
            fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(blocks):
        for name, fn in fns.items():
            total = 0.0
            for _ in range(calls):
                if before is not None:
                    before()
                start = time.perf_counter()
                fn()
                total += time.perf_counter() - start
            times[name].append(1e3 * total / calls)
    return {n: {"min_ms": min(t), "median_ms": statistics.median(t)} for n, t in times.items()}


def parts(blocks: int) -> dict:
    modules = make_a3c_modules(throughput.NUM_ACTIONS)
    network, loss = modules.network, throughput.trainer_loss(modules)
    shared = SharedParameters.from_config(network.parameters(), throughput._optim_cfg("tf"))
    learner = A3CLearner(loss, shared)
    params = shared.params
    segment = throughput.fake_segment()
    states = torch.randint(0, 256, (throughput.T_MAX + 1, 4, 88, 88), dtype=torch.uint8)

    def floor_backward() -> None:
        logits, value = network(states)
        (logits.sum() + value.sum()).backward()

    def floor_grad() -> None:
        logits, value = network(states)
        torch.autograd.grad(logits.sum() + value.sum(), params)

    def forward() -> None:
        with torch.no_grad():
            network(states)

    def loss_forward() -> None:
        with torch.no_grad():
            loss(segment)

    def loss_grad() -> None:
        torch.autograd.grad(total_loss(loss(segment)), params, allow_unused=True)

    fns = {
        "floor_backward": floor_backward,
        "floor_autograd_grad": floor_grad,
        "network_forward": forward,
        "loss_forward": loss_forward,
        "loss_autograd_grad": loss_grad,
        "update": lambda: learner.update(segment),
    }
    return timed(fns, blocks, calls=5)


class FusedClipStep:
    """The clipping and the optimizer step compiled as one graph."""

    def __init__(self, optimizer: torch.optim.Optimizer):
        self.optimizer = optimizer
        self.run = CompiledFunction(self._clip_and_step, "the clipping and the step")

    def _clip_and_step(self, grads: list[torch.Tensor]) -> torch.Tensor:
        norm = clip_by_global_norm_(grads, CLIP)
        self.optimizer.step()
        return norm

    def __call__(self, params: list[torch.nn.Parameter]) -> torch.Tensor:
        return self.run([p.grad for p in params])


def clip_then_step(optimizer: torch.optim.Optimizer, clip: Callable) -> Callable:
    step = CompiledFunction(optimizer.step, "the optimizer step")

    def run(params: list[torch.nn.Parameter]) -> None:
        clip(params)
        step()

    return run


def step(blocks: int) -> dict:
    variants = {
        "clip_by_global_norm_then_compiled_step": lambda opt: clip_then_step(
            opt, lambda ps: clip_by_global_norm_([p.grad for p in ps], CLIP)
        ),
        "torch_clip_grad_norm_then_compiled_step": lambda opt: clip_then_step(
            opt, lambda ps: torch.nn.utils.clip_grad_norm_(ps, CLIP)
        ),
        "fused_compiled": FusedClipStep,
    }
    fns = {}
    for name, make in variants.items():
        params = list(make_a3c_modules(throughput.NUM_ACTIONS).network.parameters())
        for p in params:
            # a global norm of about 0.2, under the clip: the gradients keep their scale
            p.grad = 1e-4 * torch.randn_like(p)
        fns[name] = (make(make_optimizer(params, throughput._optim_cfg("tf"))), params)
    flush = torch.zeros(64 * 2**20 // 4)
    steps = {name: (lambda f=f, ps=ps: f(ps)) for name, (f, ps) in fns.items()}
    return {
        "warm": timed(steps, blocks, calls=10),
        # touching 64 MB, more than the caches hold, before each (untimed)
        "cold": timed(steps, blocks, calls=10, before=lambda: flush.add_(1.0)),
    }


def threads(blocks: int, updates: int = 20) -> dict:
    modules = make_a3c_modules(throughput.NUM_ACTIONS)
    shared = SharedParameters.from_config(modules.network.parameters(), throughput._optim_cfg("tf"))
    one = A3CLearner(throughput.trainer_loss(modules), shared)
    copies = []
    for _ in range(2):
        # synchronised from the global network before each segment (local_updates)
        local = make_a3c_modules(throughput.NUM_ACTIONS)
        copies.append((throughput.trainer_loss(local), list(local.network.parameters())))
    segment = throughput.fake_segment()

    def local_updates(loss: TBA3CLoss, params: list[torch.nn.Parameter], n: int) -> None:
        for _ in range(n):
            shared.sync_to(params)
            grads = torch.autograd.grad(total_loss(loss(segment)), params, allow_unused=True)
            shared.apply_gradients(grads)

    def one_learner() -> None:
        torch.set_num_threads(2)
        for _ in range(updates):
            one.update(segment)

    def two_learners() -> None:
        torch.set_num_threads(1)
        workers = [
            threading.Thread(target=local_updates, args=(*copy, updates // 2)) for copy in copies
        ]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()

    timings = timed({"one": one_learner, "two": two_learners}, blocks, calls=1)
    samples = updates * throughput.T_MAX
    rates = {
        f"{name}_samples_per_s": {
            "best": 1e3 * samples / t["min_ms"],
            "median": 1e3 * samples / t["median_ms"],
        }
        for name, t in timings.items()
    }
    rates["two_vs_one_median"] = (
        rates["two_samples_per_s"]["median"] / rates["one_samples_per_s"]["median"]
    )
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1, help="torch threads: parts, step")
    parser.add_argument("--blocks", type=int, default=8, help="interleaved blocks per figure")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    result = {"threads": args.threads, "parts": parts(args.blocks), "step": step(args.blocks)}
    result["learner_threads"] = threads(max(args.blocks // 2, 3))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
