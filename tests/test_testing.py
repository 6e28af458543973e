"""The testing score: the batch-1 player's arithmetic, the background process's snapshot
semantics and order, and a resumed run playing the test its checkpoint was written for."""

from __future__ import annotations

import csv
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import psutil
import pytest
import torch
from cartpole import cartpole_parts
from hydra import compose, initialize_config_dir
from torch import nn

from torchrl_saev.train import CONF_DIR, trainer_config
from torchrl_saev.training import testing_score as ts
from torchrl_saev.training.background_testing import BackgroundTesting, InlineTesting
from torchrl_saev.training.background_testing import TestingFailed as Failed
from torchrl_saev.training.background_testing import TestRequest as Request
from torchrl_saev.training.trainer import Trainer


class CountingGame(gym.Env):
    """Games of ``length`` steps scoring 1 a step, a life lost every ``life`` steps."""

    def __init__(self, length: int, life: int):
        self.length, self.life = length, life
        self.observation_space = gym.spaces.Dict(
            {"pixels": gym.spaces.Box(0, 255, (4, 8, 8), dtype=np.uint8)}
        )
        self.action_space = gym.spaces.Discrete(2)
        self.t = 0
        self.resets = 0

    def _info(self, over: bool) -> dict:
        return {"episode_score": np.array([float(self.t)]), "game_over": np.array([over])}

    def reset(self, *, seed=None, options=None):
        self.resets += 1
        if self.t >= self.length or seed is not None:
            self.t = 0
        return {"pixels": np.zeros((4, 8, 8), np.uint8)}, self._info(False)

    def step(self, action):
        self.t += 1
        over = self.t >= self.length
        life_lost = not over and self.t % self.life == 0
        return (
            {"pixels": np.zeros((4, 8, 8), np.uint8)},
            1.0,
            over or life_lost,
            False,
            self._info(over),
        )


class Logits(nn.Module):
    def __init__(self):
        super().__init__()
        self.bias = nn.Parameter(torch.zeros(2))

    def forward(self, pixels: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.bias.expand(pixels.shape[0], 2), torch.zeros(pixels.shape[0], 1)


@pytest.mark.parametrize(
    "steps,expected", [(25, ts.TestingScore(10.0, 2, 25)), (7, ts.TestingScore(7.0, 0, 7))]
)
def test_gym_player_averages_finished_games(steps, expected):
    env = CountingGame(length=10, life=3)  # life losses at 3, 6, 9 continue the game
    score = ts.play_gym_games(env, Logits(), steps, torch.Generator().manual_seed(0))
    assert score == expected


@dataclass(frozen=True)
class BiasScore:
    """A player whose score is the policy bias it was handed: shows which weights it tested."""

    fail: bool = False

    def build(self, network, policy):
        return BiasPlayer(network, self.fail)


class BiasPlayer:
    def __init__(self, network, fail):
        self.network, self.fail, self.env = network, fail, None

    def load_state_dict(self, state):
        self.network.load_state_dict(state)

    def play(self, steps):
        if self.fail:
            raise RuntimeError("no game today")
        return ts.TestingScore(float(self.network.bias.detach().sum()), steps, steps)


def test_background_tests_the_snapshot_in_order():
    network = Logits()
    testing = BackgroundTesting(BiasScore(), network, network)
    try:
        for step in (0, 10, 20):
            with torch.no_grad():
                network.bias.fill_(step)
            testing.submit(Request(step, 0.0, 5), network)
        with torch.no_grad():
            network.bias.fill_(-1.0)  # after the last submission: not what was tested
        results = testing.wait()
    finally:
        testing.close()
    assert [r.request.step for r in results] == [0, 10, 20]
    assert [r.score.score for r in results] == [0.0, 20.0, 40.0]
    assert testing.pending == 0


def test_background_failure_is_raised_with_the_child_traceback():
    network = Logits()
    testing = BackgroundTesting(BiasScore(fail=True), network, network)
    try:
        testing.submit(Request(0, 0.0, 5), network)
        with pytest.raises(Failed, match="no game today"):
            testing.wait()
    finally:
        testing.close()


def test_inline_plays_on_submission():
    network = Logits()
    testing = InlineTesting(BiasScore(), network, network)
    with torch.no_grad():
        network.bias.fill_(2.0)
    testing.submit(Request(3, 0.0, 5), network)
    assert [r.score.score for r in testing.poll()] == [4.0]
    assert testing.poll() == []


def cartpole_trainer(run_dir, *overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose(
            "config",
            overrides=[f"run_dir={run_dir}", "algo=a3c", "eval.steps=50", "eval.background=false"]
            + list(overrides),
        )
    return Trainer(trainer_config(cfg), cartpole_parts())


def score_rows(run_dir) -> list[int]:
    if not (run_dir / "scores.csv").exists():
        return []
    with open(run_dir / "scores.csv") as f:
        return [int(r["step"]) for r in csv.DictReader(f)]


def test_resume_plays_the_test_a_kill_cut_short(tmp_path):
    first = cartpole_trainer(tmp_path)
    first.step, first.next_eval = 400, 800
    first.save()  # as at a testing step, killed before the score was written
    assert score_rows(tmp_path) == []
    second = cartpole_trainer(tmp_path, "total_steps=400")
    second.resume(tmp_path)
    second.train()
    assert score_rows(tmp_path) == [400]
    third = cartpole_trainer(tmp_path, "total_steps=400")
    third.resume(tmp_path)
    third.train()
    assert score_rows(tmp_path) == [400]  # played once: the row was there


ORPHAN_SCRIPT = """
import os, sys
sys.path.insert(0, {tests!r})
from test_testing import BiasScore, Logits
from torchrl_saev.training.background_testing import BackgroundTesting
network = Logits()
testing = BackgroundTesting(BiasScore(), network, network)
print(testing._process.pid, flush=True)
os._exit(0)  # as kill -9: no close(), no stop request
"""


def test_testing_process_ends_with_a_killed_trainer(tmp_path):
    tests = str(Path(__file__).parent)
    proc = subprocess.run(
        [sys.executable, "-c", ORPHAN_SCRIPT.format(tests=tests)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    child = int(proc.stdout.split()[0])
    deadline = time.time() + 30
    while psutil.pid_exists(child) and psutil.Process(child).status() != psutil.STATUS_ZOMBIE:
        assert time.time() < deadline, "the testing process outlived its trainer"
        time.sleep(0.5)
