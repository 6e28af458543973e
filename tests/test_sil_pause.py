"""The asynchronous SIL thread yields to ``paused()`` within one round, however busy it is."""

from __future__ import annotations

import copy
import threading
import time
from collections.abc import Callable

import torch
from tensordict import TensorDict

from torchrl_saev.training.episodes import EpisodeQueue
from torchrl_saev.training.shared_parameters import SharedParameters
from torchrl_saev.training.sil_learner import SILLearner

ROUND = 0.03  # seconds a fake round takes
MINIBATCHES = 2


class SlowMemory:
    """Always ready; each sample takes a share of a round, as a memory-bound SIL round does."""

    prioritized = False
    demo_fraction = 0.0

    def __len__(self) -> int:
        return 10_000

    def add_episode(self, episode: TensorDict) -> None:
        raise AssertionError("no episodes are queued in these tests")

    def sample(self, batch_size: int) -> TensorDict:
        time.sleep(ROUND / MINIBATCHES)
        return TensorDict(
            {
                "observation": torch.ones(batch_size, 3),
                "is_demo": torch.zeros(batch_size, dtype=torch.bool),
            },
            batch_size=[batch_size],
        )


class SquareLoss(torch.nn.Module):
    def __init__(self, model: torch.nn.Module):
        super().__init__()
        self.model = model

    def forward(self, batch: TensorDict) -> TensorDict:
        return TensorDict({"loss_sil_policy": self.model(batch["observation"]).pow(2).mean()})


def busy_sil() -> SILLearner:
    model = torch.nn.Linear(3, 1)
    local = copy.deepcopy(model)
    optimizer = torch.optim.SGD(model.parameters(), lr=1e-3)
    network = SharedParameters(model.parameters(), optimizer, None)
    return SILLearner(
        SlowMemory(),
        SquareLoss(local),
        network,
        EpisodeQueue(),
        list(local.parameters()),
        batch_size=4,
        minibatches=MINIBATCHES,
        min_size=1,
    )


def wait_for_rounds(sil: SILLearner, rounds: int, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while sil.rounds < rounds:
        assert time.monotonic() < deadline, "the SIL thread ran no rounds"
        time.sleep(0.001)


def test_paused_enters_within_a_round_and_no_round_runs_inside():
    sil = busy_sil()
    sil.start()
    waits, finished = [], []
    try:
        wait_for_rounds(sil, 1)
        for _ in range(30):
            time.sleep(ROUND / 2)  # into a round, so each entry has one to wait out
            before, begin = sil.rounds, time.monotonic()
            with sil.paused():
                waits.append(time.monotonic() - begin)
                inside = sil.rounds
                finished.append(inside - before)
                time.sleep(2 * ROUND)
                assert sil.rounds == inside
            wait_for_rounds(sil, inside + 1)  # and it resumes after the block
    finally:
        sil.stop()
    assert max(waits) < 3 * ROUND, waits
    # only the running round finishes before an entry (with the unfair lock, one
    # entry in four or so let more through); once, one may end just as paused()
    # is called and the next one start
    assert sum(n > 1 for n in finished) <= 1, finished


def in_thread(body: Callable[[], None], timeout: float = 5.0) -> None:
    """Runs ``body`` in a daemon thread, so a deadlock fails the test rather than hanging it."""
    errors: list[BaseException] = []

    def run() -> None:
        try:
            body()
        except BaseException as err:
            errors.append(err)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(timeout)
    assert not thread.is_alive(), "deadlocked"
    if errors:
        raise errors[0]


def test_paused_nests_and_stop_works_while_paused():
    sil = busy_sil()
    sil.start()
    wait_for_rounds(sil, 1)

    def nested_then_stop() -> None:
        with sil.paused(), sil.paused():
            inside = sil.rounds
            sil.stop()
        assert sil.rounds == inside

    in_thread(nested_then_stop)


def test_stop_while_a_pause_waits_for_the_round():
    sil = busy_sil()
    sil.start()
    wait_for_rounds(sil, 1)
    entered = threading.Event()

    def pause() -> None:
        with sil.paused():
            entered.set()

    pauser = threading.Thread(target=pause)
    pauser.start()
    sil.stop()
    pauser.join(timeout=5.0)
    assert entered.is_set() and not pauser.is_alive()
