"""The trainer learns: A3C with TBA3CLoss and an MLP on CartPole-v1."""

from __future__ import annotations

import csv

import pytest
import torch
from cartpole import cartpole_env, cartpole_parts

from torchrl_saev.training.config import (
    CollectorConfig,
    EvalConfig,
    LoggerConfig,
    OptimConfig,
    TrainerConfig,
)
from torchrl_saev.training.testing_score import TorchRLTesting
from torchrl_saev.training.trainer import Trainer


@pytest.mark.slow
def test_a3c_reaches_150_on_cartpole(tmp_path):
    """Built as a library user would, without Hydra: typed settings and the parts."""
    torch.manual_seed(0)
    config = TrainerConfig(
        run_dir=str(tmp_path),
        total_steps=60_000,
        # the paper's optim.kind=tf starts from a mean square of 1, so its first
        # hundreds of steps are tiny: best 132 in these 60k steps (lr 1e-2 diverges)
        optim=OptimConfig(kind="torch", lr=1e-3),
        collector=CollectorConfig(num_actors=8, num_workers=2),
        eval=EvalConfig(interval=10_000, steps=3_000, num_envs=6, at_start=False),
        logger=LoggerConfig(log_interval=5_000),
    )
    parts = cartpole_parts()
    parts.testing = TorchRLTesting(cartpole_env, 6, 123, game_over_key=parts.game_over_key)
    Trainer(config, parts).train()
    with open(tmp_path / "scores.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["step"]) for r in rows][:1] == [10000]
    assert int(rows[-1]["step"]) >= 60000
    best = max(float(r["score"]) for r in rows)
    assert best >= 150, rows
    assert (tmp_path / "checkpoints" / "last.pt").is_file()
    assert (tmp_path / "config.yaml").is_file()
