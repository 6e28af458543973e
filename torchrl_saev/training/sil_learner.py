"""The SIL learner of Algorithm 1: replay minibatches from D, update the global network.

It runs beside the A3C learner either asynchronously (its own thread, as in
the paper) or interleaved (rounds run after A3C updates, which is deterministic
and what the tests use). The trainer does not know which: it calls
:meth:`SILLearner.begin`, :meth:`SILLearner.after_a3c_update` and
:meth:`SILLearner.end`, and the mode decides what they do. The ``max_sample_ratio`` setting caps
how many SIL samples it may consume per A3C sample, because on a small machine
an unthrottled SIL thread takes the cores the actors need.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator, Sequence

import torch
from tensordict import TensorDict

from torchrl_saev.models.precision import precision_autocast
from torchrl_saev.objectives.common import total_loss
from torchrl_saev.training.config import SIL_MODES
from torchrl_saev.training.episodes import EpisodeQueue
from torchrl_saev.training.shared_parameters import SharedParameters


class SILLearner:
    """Drains finished episodes into the memory and runs rounds of ``minibatches`` updates.

    Args:
        memory: a :class:`~torchrl_saev.replay.SILMemory`.
        loss_module: a :class:`~torchrl_saev.objectives.SILLoss` on the learner's own
            copy of the network, whose parameters are ``local_params``.
        shared: the global :class:`SharedParameters`.
        local_params: the copy's parameters, in the order of ``shared.params``;
            synchronised from the global ones before each round.
        episodes: the actors' :class:`EpisodeQueue`.
        batch_size, minibatches, min_size: the paper's M = 4 minibatches of 512
            once D holds 2,048 transitions.
        max_sample_ratio: at most this many SIL samples per A3C sample (``None``:
            no cap).
        rounds_per_update: in interleaved mode, SIL rounds per A3C update.
        mode: ``"async"``, a thread of its own between :meth:`begin` and :meth:`end`
            (the paper), or ``"interleaved"``, rounds run by :meth:`after_a3c_update`.
        extra_losses: loss modules on the learner's copy whose ``loss_*`` entries are
            added on the same minibatches (e.g. a
            :class:`~torchrl_saev.objectives.DemoSupervisedLoss`).
        precision: ``"bf16"`` runs the losses' forward under bf16 autocast on ``device``
            (:mod:`torchrl_saev.models.precision`); ``"fp32"``, the paper's, does not.
    """

    def __init__(
        self,
        memory,
        loss_module: torch.nn.Module,
        shared: SharedParameters,
        episodes: EpisodeQueue,
        local_params: list[torch.nn.Parameter],
        *,
        batch_size: int = 512,
        minibatches: int = 4,
        min_size: int = 2048,
        max_sample_ratio: float | None = None,
        rounds_per_update: float = 1.0,
        device: torch.device | str = "cpu",
        mode: str = "async",
        extra_losses: Sequence[torch.nn.Module] = (),
        precision: str = "fp32",
    ):
        if mode not in SIL_MODES:
            raise ValueError(f"SILLearner: mode={mode!r}; expected one of {SIL_MODES}")
        self.memory = memory
        self.loss_module = loss_module
        self.extra_losses = list(extra_losses)
        self.shared = shared
        self.mode = mode
        self.episodes = episodes
        self.local_params = local_params
        self.batch_size = batch_size
        self.minibatches = minibatches
        self.min_size = min_size
        self.max_sample_ratio = max_sample_ratio
        self.rounds_per_update = rounds_per_update
        self.device = torch.device(device)
        self.autocast = precision_autocast(precision, device)
        self._credit = 0.0
        self.samples = 0
        self.rounds = 0
        self.demo_samples = 0
        self.last_metrics: TensorDict | None = None
        self._a3c_samples = 0
        self._stop = threading.Event()
        # a plain lock re-taken by the loop at once is not handed to a waiting
        # trainer (locks are not fair), so pauses are counted and the loop checks them
        self._pause = threading.Condition()
        self._pauses = 0
        self._in_round = False
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None

    def drain(self) -> int:
        """Moves queued episodes into D; returns how many transitions were added."""
        added = 0
        for episode in self.episodes.drain():
            self.memory.add_episode(episode)
            added += episode.shape[0]
        return added

    def ready(self) -> bool:
        if len(self.memory) < self.min_size:
            return False
        if self.max_sample_ratio is None:
            return True
        return self.samples + self.batch_size * self.minibatches <= (
            self.max_sample_ratio * self._a3c_samples
        )

    def _minibatch(self) -> TensorDict:
        batch = self.memory.sample(self.batch_size).to(self.device)
        with self.autocast():
            losses = self.loss_module(batch)
            for extra in self.extra_losses:
                losses.update(extra(batch))
        grads = torch.autograd.grad(total_loss(losses), self.local_params, allow_unused=True)
        self.shared.apply_gradients(grads, source="sil")
        if self.memory.prioritized:
            self.memory.update_priority(
                batch["index"], batch["sil_priority"], generation=batch["index_generation"]
            )
        self.samples += batch.shape[0]
        self.demo_samples += int(batch["is_demo"].sum())
        return losses.detach()

    def round(self) -> TensorDict | None:
        """Drain the queue and, when D is large enough, run one round of M minibatches."""
        self.drain()
        if not self.ready():
            return None
        self.shared.sync_to(self.local_params)
        metrics = torch.stack([self._minibatch() for _ in range(self.minibatches)]).mean()
        self.rounds += 1
        self.last_metrics = metrics
        return metrics

    def record_a3c_samples(self, count: int) -> None:
        """Tells the learner how many samples the A3C learner consumed (for the ratio)."""
        self._a3c_samples += count

    # the trainer's hooks: what they do depends on the mode
    def begin(self) -> None:
        """Before the first A3C update: starts the thread in async mode."""
        if self.mode == "async":
            self.start()

    def after_a3c_update(self, samples: int, updates: int) -> None:
        """After A3C consumed ``samples`` in ``updates`` updates: the rounds owed in
        interleaved mode; in async mode, re-raises an error of the thread."""
        self.record_a3c_samples(samples)
        if self.mode == "interleaved":
            self.run_interleaved(updates)
        else:
            self.check()

    def end(self) -> None:
        """After the last update: stops the thread (a no-op in interleaved mode)."""
        self.stop()

    def run_interleaved(self, updates: int) -> int:
        """Interleaved mode: the rounds owed after ``updates`` A3C updates; returns how many ran."""
        self._credit += self.rounds_per_update * updates
        ran = 0
        while self._credit >= 1.0:
            self._credit -= 1.0
            if self.round() is None:
                break
            ran += 1
        return ran

    def counters(self) -> dict[str, float]:
        """What a checkpoint keeps so the logged ratios continue across a resume."""
        return {
            "samples": self.samples,
            "rounds": self.rounds,
            "demo_samples": self.demo_samples,
            "a3c_samples": self._a3c_samples,
        }

    def load_counters(self, counters: dict[str, float]) -> None:
        self.samples = int(counters["samples"])
        self.rounds = int(counters["rounds"])
        self.demo_samples = int(counters["demo_samples"])
        self._a3c_samples = int(counters["a3c_samples"])

    def metrics(self) -> dict[str, float]:
        """SIL figures for the log: sample ratio, demo share, D's size, the last losses."""
        out = {
            "sil/rounds": float(self.rounds),
            "sil/memory_size": float(len(self.memory)),
            "sil/sample_ratio": self.samples / max(self._a3c_samples, 1),
            "sil/demo_sample_share": self.demo_samples / max(self.samples, 1),
            "sil/memory_demo_fraction": float(self.memory.demo_fraction),
            "sil/episodes_dropped": float(self.episodes.dropped),
        }
        if self.last_metrics is not None:
            out.update({f"sil/{k}": float(v) for k, v in self.last_metrics.items()})
        return out

    # asynchronous mode
    def _loop(self) -> None:
        try:
            while True:
                with self._pause:
                    while self._pauses and not self._stop.is_set():
                        self._pause.wait()
                    if self._stop.is_set():
                        return
                    self._in_round = True
                try:
                    done = self.round()
                finally:
                    with self._pause:
                        self._in_round = False
                        self._pause.notify_all()
                if done is None:
                    self._stop.wait(0.01)
        except BaseException as err:  # surfaced by check() in the trainer's thread
            self._error = err

    @contextlib.contextmanager
    def paused(self) -> Iterator[None]:
        """No SIL round runs inside this block; entering waits for the current
        round only. Blocks may nest or come from several threads."""
        with self._pause:
            self._pauses += 1
        try:
            with self._pause:
                while self._in_round:
                    self._pause.wait()
            yield
        finally:
            with self._pause:
                self._pauses -= 1
                self._pause.notify_all()

    def start(self) -> None:
        self._thread = threading.Thread(target=self._loop, name="sil-learner", daemon=True)
        self._thread.start()

    def check(self) -> None:
        """Re-raises an error of the SIL thread in the caller's thread."""
        if self._error is not None:
            raise RuntimeError("the SIL learner thread failed") from self._error

    def stop(self) -> None:
        self._stop.set()
        with self._pause:
            self._pause.notify_all()  # a loop waiting out a pause sees the stop
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        self.check()
