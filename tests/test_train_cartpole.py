"""The trainer learns: A3C with TBA3CLoss and an MLP on CartPole-v1."""

from __future__ import annotations

import csv

import pytest
import torch
from cartpole import cartpole_env, cartpole_parts
from hydra import compose, initialize_config_dir

from torchrl_saev.train import CONF_DIR
from torchrl_saev.training.testing_score import TorchRLTesting
from torchrl_saev.training.trainer import Trainer


@pytest.mark.slow
def test_a3c_reaches_150_on_cartpole(tmp_path):
    torch.manual_seed(0)
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose(
            "config",
            overrides=[
                f"run_dir={tmp_path}",
                "algo=a3c",
                "total_steps=60000",
                "optim.lr=1e-3",
                # the paper's optim.kind=tf starts from a mean square of 1, so its first
                # hundreds of steps are tiny: best 132 in these 60k steps (lr 1e-2 diverges)
                "optim.kind=torch",
                "collector.num_actors=8",
                "collector.num_workers=2",
                "eval.interval=10000",
                "eval.steps=3000",
                "eval.num_envs=6",
                "eval.at_start=false",
                "logger.log_interval=5000",
            ],
        )
    parts = cartpole_parts()
    parts.testing = TorchRLTesting(cartpole_env, 6, 123, game_over_key=parts.game_over_key)
    Trainer(cfg, parts).train()
    with open(tmp_path / "scores.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["step"]) for r in rows][:1] == [10000]
    assert int(rows[-1]["step"]) >= 60000
    best = max(float(r["score"]) for r in rows)
    assert best >= 150, rows
    assert (tmp_path / "checkpoints" / "last.pt").is_file()
