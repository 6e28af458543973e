"""Conventions the learners and the trainer share: every loss_* term is trained, the SIL
mode lives behind the learner's hooks, typed configs come from plain mappings."""

from __future__ import annotations

import copy

import pytest
import torch
from cartpole import cartpole_parts
from tensordict import TensorDict
from torch import nn

from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.training import background_testing as bt
from torchrl_saev.training.a3c_learner import A3CLearner
from torchrl_saev.training.config import TrainerConfig
from torchrl_saev.training.episodes import EpisodeQueue
from torchrl_saev.training.shared_parameters import SharedParameters
from torchrl_saev.training.sil_learner import SILLearner
from torchrl_saev.training.trainer import Trainer


class TwoTermLoss(nn.Module):
    """``loss_a = w.sum()``, ``loss_new = 3 * w.sum()`` and a metric that is no loss."""

    def __init__(self, weight: nn.Parameter):
        super().__init__()
        self.weight = weight

    def forward(self, td):
        total = self.weight.sum()
        return TensorDict(
            {"loss_a": total, "loss_new": 3 * total, "metric": 100 * total}, batch_size=[]
        )


def test_the_a3c_learner_trains_every_loss_term():
    weight = nn.Parameter(torch.zeros(2))
    shared = SharedParameters([weight], torch.optim.SGD([weight], lr=0.1), None)
    A3CLearner(TwoTermLoss(weight), shared).update(TensorDict({}, batch_size=[20]))
    # d(loss_a + loss_new)/dw = 1 + 3 per entry, the metric is not a loss
    assert weight.tolist() == pytest.approx([-0.4, -0.4])


class OneBatchMemory:
    prioritized = False
    demo_fraction = 0.0

    def __len__(self):
        return 10_000

    def add_episode(self, episode):
        pass

    def sample(self, n):
        return TensorDict({"is_demo": torch.zeros(n, dtype=torch.bool)}, batch_size=[n])


def sil_learner(mode: str, extra: bool = False, loss=TwoTermLoss, **options):
    """A SIL learner stepping one weight with SGD on ``loss(its copy of the weight)``."""
    weight = nn.Parameter(torch.zeros(2))
    local = copy.deepcopy(weight)
    shared = SharedParameters([weight], torch.optim.SGD([weight], lr=0.1), None)
    sil = SILLearner(
        OneBatchMemory(),
        loss(local),
        shared,
        EpisodeQueue(),
        [local],
        batch_size=4,
        minibatches=1,
        min_size=1,
        rounds_per_update=1.0,
        mode=mode,
        extra_losses=[ExtraLoss(local)] if extra else (),
        **options,
    )
    return sil, weight


class ExtraLoss(nn.Module):
    """``loss_extra = 5 * w.sum()`` on the same minibatch."""

    def __init__(self, weight: nn.Parameter):
        super().__init__()
        self.weight = weight

    def forward(self, td):
        assert td.batch_size == torch.Size([4])  # SIL's own minibatch
        return TensorDict({"loss_extra": 5 * self.weight.sum()}, batch_size=[])


def test_the_sil_learner_adds_its_extra_losses_on_the_same_minibatches():
    sil, weight = sil_learner("interleaved", extra=True)
    sil.begin()
    sil.after_a3c_update(samples=20, updates=1)
    sil.end()
    # d(loss_a + loss_new + loss_extra)/dw = 1 + 3 + 5 per entry
    assert weight.tolist() == pytest.approx([-0.9, -0.9])
    assert "loss_extra" in sil.last_metrics.keys()


def test_the_sil_learner_trains_every_loss_term_and_its_mode_decides_the_hooks():
    sil, weight = sil_learner("interleaved")
    sil.begin()
    assert sil._thread is None  # no thread in interleaved mode
    sil.after_a3c_update(samples=20, updates=1)
    assert sil.rounds == 1 and sil.samples == 4
    assert weight.tolist() == pytest.approx([-0.4, -0.4])
    sil.end()

    sil, weight = sil_learner("async")
    sil.begin()
    try:
        assert sil._thread is not None and sil._thread.is_alive()
        sil.after_a3c_update(samples=20, updates=1)  # no rounds here: the thread runs them
    finally:
        sil.end()
    assert sil._thread is None and sil.rounds >= 1
    with pytest.raises(ValueError, match="mode='sometimes'"):
        sil_learner("sometimes")


def test_the_trainer_stores_the_return_space_and_calls_on_scores(tmp_path):
    parts = cartpole_parts()
    parts.return_space = ReturnSpace(gamma=0.9, transformed=False)
    drawn = []
    trainer = Trainer(TrainerConfig(str(tmp_path)), parts, on_scores=drawn.append)
    trainer.save()
    state = load_checkpoint(RunDir(tmp_path).checkpoint)
    assert ReturnSpace.from_dict(state["return_space"]) == parts.return_space
    trainer.logger = trainer._make_logger()
    result = bt.TestResult(bt.TestRequest(0, 0.0, 10), bt.TestingScore(1.0, 1, 10), 0.1)
    trainer._record([result])
    assert [run.path for run in drawn] == [tmp_path]
    assert RunDir(tmp_path).score_steps() == [0]

    def broken(run):
        raise RuntimeError("no figure today")

    trainer.on_scores = broken  # a failing callback is logged, training goes on
    trainer._record([result])
    assert RunDir(tmp_path).score_steps() == [0, 0]
