"""Testing scores measured beside training, in a process of their own.

The paper's testing plays 125,000 agent steps with the policy of the step being
tested. Played in the trainer's thread (one env: ~430 agent steps/s here) that
stalls the learner and the actors for ~5 minutes per test, with the actors' core
idle, ~4 hours of a 50M-step run. :class:`BackgroundTesting` plays it in its own
process on a snapshot of the weights taken at that step, so it measures the same
thing (that step's policy, one game stream, sampled actions) while training goes
on. :class:`InlineTesting` plays it in the caller's thread, blocking; it is
deterministic, and what ``eval.background=false`` selects.

Both take tests with :meth:`submit` and hand back finished ones, in the order
submitted, from :meth:`poll` and :meth:`wait`.
"""

from __future__ import annotations

import copy
import queue
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import torch
import torch.multiprocessing as mp
from tensordict.nn import TensorDictModuleBase
from torch import nn

from torchrl_saev.artefacts.game_video import GameVideo
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.training.testing_score import TestingPlayer, TestingScore


class TestingSpec(Protocol):
    """A picklable recipe for a testing player (:mod:`~torchrl_saev.training.testing_score`)."""

    def build(self, network: nn.Module, policy: TensorDictModuleBase) -> TestingPlayer: ...


@dataclass
class TestRequest:
    step: int
    wall_time: float
    steps: int
    video_run: Path | None = None  # record the first game into this run's videos/


@dataclass
class TestResult:
    request: TestRequest
    score: TestingScore
    seconds: float  # wall time of the play, the video's encoding included
    video: Path | None = None


def play(player: TestingPlayer, request: TestRequest) -> TestResult:
    start = time.perf_counter()
    if request.video_run is None:
        score = player.play(request.steps)
        return TestResult(request, score, time.perf_counter() - start)
    run = RunDir(request.video_run)
    video = GameVideo(run.video_draft(request.step))
    try:
        score = player.play(request.steps, video)
    finally:
        video.close()
    for earlier in run.step_videos(request.step):  # this step's test played again
        earlier.unlink()
    path = video.finish(run.video(request.step, video.score))
    return TestResult(request, score, time.perf_counter() - start, path)


class TestingFailed(RuntimeError):
    """The testing process raised or died."""


def snapshot(network: nn.Module) -> dict[str, torch.Tensor]:
    """A CPU copy of ``network``'s weights that later updates do not touch."""
    return {k: v.detach().to("cpu", copy=True) for k, v in network.state_dict().items()}


class InlineTesting:
    """Plays each test in the caller's thread, on the live weights, when it is submitted."""

    def __init__(self, spec: TestingSpec, network: nn.Module, policy: TensorDictModuleBase):
        self.player = spec.build(network, policy)
        self._done: list[TestResult] = []

    def submit(self, request: TestRequest, network: nn.Module) -> None:
        self._done.append(play(self.player, request))

    def poll(self) -> list[TestResult]:
        done, self._done = self._done, []
        return done

    def wait(self) -> list[TestResult]:
        return self.poll()

    @property
    def pending(self) -> int:
        return 0

    def close(self) -> None:
        close = getattr(self.player.env, "close", None)
        if close is not None:
            close()


def _next_request(requests):
    """The next request, or ``None`` once the trainer asks to stop or has died (a
    ``kill -9`` never sends the stop: the process must not outlive it)."""
    parent = mp.parent_process()
    while True:
        try:
            return requests.get(timeout=5.0)
        except queue.Empty:
            if parent is not None and not parent.is_alive():
                return None


def _serve(spec: TestingSpec, modules, requests, results, threads: int) -> None:
    """The testing process: one player, tests in order until a ``None`` request."""
    torch.set_num_threads(threads)  # batch-1 forwards gain nothing from more threads
    try:
        network, policy = modules
        player = spec.build(network, policy)
        while (item := _next_request(requests)) is not None:
            request, state = item
            player.load_state_dict(state)
            results.put(play(player, request))
    except BaseException:  # surfaced by the trainer's poll()
        results.put(traceback.format_exc())


class BackgroundTesting:
    """Plays each test in a spawned process on a snapshot of the weights at submission.

    Args:
        spec: builds the player in the testing process.
        network: the trainer's network; the process gets a copy, and each test a
            :func:`snapshot` of its weights.
        policy: the trainer's policy module over ``network``.
        threads: torch threads of the testing process.
    """

    def __init__(
        self,
        spec: TestingSpec,
        network: nn.Module,
        policy: TensorDictModuleBase,
        threads: int = 1,
    ):
        context = mp.get_context("spawn")
        self._requests = context.Queue()
        self._results = context.Queue()
        # a copy: the live parameters may sit in shared memory, and a pickled
        # shared tensor would be the same memory in the testing process
        modules = copy.deepcopy((network, policy))
        self._process = context.Process(
            target=_serve,
            args=(spec, modules, self._requests, self._results, threads),
            name="testing-score",
            # not a daemon: a player's env may start processes of its own (gymnasium's
            # AsyncVectorEnv); _next_request ends it when the trainer is gone
            daemon=False,
        )
        self._process.start()
        self._pending = 0

    @property
    def pending(self) -> int:
        return self._pending

    def submit(self, request: TestRequest, network: nn.Module) -> None:
        self._requests.put((request, snapshot(network)))
        self._pending += 1

    def _take(self, block: bool) -> TestResult | None:
        while True:
            try:
                item = self._results.get(timeout=1.0) if block else self._results.get_nowait()
                break
            except queue.Empty:
                if not self._process.is_alive():
                    raise TestingFailed(
                        f"the testing process exited with code {self._process.exitcode}"
                    ) from None
                if not block:
                    return None
        if isinstance(item, str):
            raise TestingFailed(f"the testing process failed:\n{item}")
        self._pending -= 1
        return item

    def poll(self) -> list[TestResult]:
        """The tests finished since the last call, without waiting."""
        done = []
        while self._pending and (result := self._take(block=False)) is not None:
            done.append(result)
        return done

    def wait(self) -> list[TestResult]:
        """Every submitted test, waiting for those still playing."""
        return [self._take(block=True) for _ in range(self._pending)]

    def close(self) -> None:
        if self._process.is_alive():
            self._requests.put(None)
            self._process.join(timeout=30)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()


def make_testing(
    spec: TestingSpec,
    network: nn.Module,
    policy: TensorDictModuleBase,
    *,
    background: bool,
) -> InlineTesting | BackgroundTesting:
    return (
        BackgroundTesting(spec, network, policy)
        if background
        else InlineTesting(spec, network, policy)
    )
