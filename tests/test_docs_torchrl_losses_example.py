"""docs/torchrl_losses.md's example of h in TorchRL's own losses runs and trains in h-space."""

from __future__ import annotations

import re
from pathlib import Path

import torch

from torchrl_saev.objectives import TransformedBellmanEstimator

PAGE = Path(__file__).resolve().parents[1] / "docs" / "torchrl_losses.md"


def test_readme_ppo_sil_example_runs_with_h_targets():
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(), flags=re.S)
    (example,) = [b for b in blocks if "ClipPPOLoss" in b]
    torch.manual_seed(0)
    scope: dict = {}
    exec(compile(example, str(PAGE), "exec"), scope)
    batch, h = scope["batch"], scope["h"]
    assert all(v.isfinite() for out in scope["losses"] for v in out.values())
    # the estimator wrote PPO's targets in h-space: bounded by h of the largest
    # undiscounted return of CartPole's 200-step batch
    assert "advantage" not in batch.keys()  # PPO's forward works on a shallow copy
    target = scope["ppo"].value_estimator.value_estimate(batch)
    plain = TransformedBellmanEstimator(gamma=0.99, value_network=scope["critic"])
    assert 0 < target.max() <= h(torch.tensor(200.0)) < plain.value_estimate(batch).max()
    # the optimizer over ppo.parameters() also trains the modules SILLoss reads
    assert {id(p) for p in scope["sil"].parameters()} <= {id(p) for p in scope["ppo"].parameters()}
