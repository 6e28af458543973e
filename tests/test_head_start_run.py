"""The ``transfer`` options and the probe in a real run of ``python -m torchrl_saev.train``."""

from __future__ import annotations

import csv
import subprocess
import sys

import pytest
import torch

from torchrl_saev.artefacts.checkpoint import load_checkpoint


@pytest.mark.slow
def test_a_probed_run_with_critic_warmup_and_kl(tmp_path, demo_root):
    run_dir = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "torchrl_saev.train",
        "+exp=smoke",
        "algo=a3ctb_sil",
        "algo.sil.load_demos=true",
        f"demos.root={demo_root}",
        "demos.download=false",
        "demos.episodes=[2]",  # one of Pong's complete ones (id 1's pkl is not public)
        f"run_dir={run_dir}",
        "total_steps=1200",
        "transfer.critic_warmup=600",
        "transfer.kl_coeff=0.5",
        "transfer.kl_decay_steps=900",  # the last 300 steps run without the penalty
        "transfer.probe.interval=200",
        "transfer.probe.states=64",
    ]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]

    with open(run_dir / "head_start.csv") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    steps = [int(r["step"]) for r in rows]
    assert steps[0] == 0 and steps == sorted(steps) and steps[-1] >= 1000
    warm = [r for r in rows if 0 < r["step"] < 600]
    assert warm, steps
    for row in warm:  # only the value head learned: the policy is the start's, exactly
        for source in ("a3c", "sil"):  # measured changes: zero means bit-identical weights
            for layer in ("conv1", "conv2", "conv3", "fc1", "fc2"):
                assert row[f"{source}_update_{layer}"] == 0.0, (source, layer, row["step"])
        assert row["a3c_update_fc3"] > 0
        # the probe's forward pass and the reference's ran in different processes or thread
        # settings; oneDNN need not give bit-equal logits (2.2e-9 seen on an AVX-512 Xeon),
        # so identical weights give a KL of float32 noise, far below a policy that moved
        assert row["kl"] < 1e-6
    assert sum(r["sil_steps"] for r in rows) > 0  # SIL stepped too, through the same filter
    last = rows[-1]
    assert last["kl"] > 1e-6 and last["a3c_update_fc2"] > 0  # moved, beyond the noise

    state = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert state["extra"]["probe_reference_logp"].shape[0] == 64
    # the KL's reference is the policy of the start: conv1 as it was, not as trained since
    reference = state["extra"]["transfer_reference"]
    conv1 = next(v for k, v in reference.items() if k.endswith("conv1.weight"))
    trained = state["network"]["trunk.conv1.weight"]
    assert conv1.shape == trained.shape and not torch.equal(conv1, trained)
    scalars = run_dir / "logs" / "train" / "scalars" / "train"
    logged = [line.split(",") for line in (scalars / "loss_transfer_kl.csv").read_text().split()]
    assert int(logged[-1][0]) > 900 and float(logged[-1][1]) == 0.0
