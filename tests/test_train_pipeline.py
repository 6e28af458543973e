"""The paper's full pipeline with a tiny budget: pre-train [SL+V+AE] on real Pong demos,
transfer all layers, load the demos into D, train A3CTB+SIL, checkpoint."""

from __future__ import annotations

import csv
import subprocess
import sys

import pytest
import yaml
from test_train_sil import logged

from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.pretraining import published


def run_train(overrides: list[str], cwd) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "torchrl_saev.train", *overrides]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return proc


@pytest.mark.slow
def test_pretrain_transfer_demos_sil(tmp_path, demo_root, monkeypatch):
    monkeypatch.setenv("TORCHRL_SAEV_DEMO_CACHE", str(tmp_path / "memmap"))  # for the child
    common = [
        "+exp=smoke",
        "pretrain=sl_v_ae",
        "pretrain.updates=30",
        "pretrain.batch_size=8",
        "pretrain.eval_interval=30",
        "pretrain.log_interval=10",
        "pretrain.checkpoint_interval=30",
        f"pretrain.cache_dir={tmp_path / 'cache'}",
        "algo=a3ctb_sil",
        "algo.sil.load_demos=true",
        "algo.sil.batch_size=32",
        "algo.sil.mode=interleaved",
        f"demos.root={demo_root}",
        "demos.download=false",
        "demos.episodes=[2]",
        "eval.at_start=true",
    ]
    run_dir = tmp_path / "run"
    run_train([*common, f"run_dir={run_dir}", "total_steps=800", "eval.interval=800"], tmp_path)

    with open(run_dir / "scores.csv") as f:
        assert [int(r["step"]) for r in csv.DictReader(f)] == [0, 800]  # step 0: after transfer
    state = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert state["extra"]["transferred"] == ["conv1", "conv2", "conv3", "fc1", "fc2", "fc3"]
    assert state["sil"]["rounds"] >= 1
    assert logged(run_dir, "memory_demo_fraction")[0] == 1.0  # D starts with the demos only
    assert logged(run_dir, "demo_sample_share")[-1] > 0.0
    (cached,) = (tmp_path / "cache").glob("*.pt")
    pretrained = load_checkpoint(cached)
    assert pretrained["update"] == 30

    # a second run with the same pre-training config reuses the cached checkpoint
    second = run_train(
        [*common, f"run_dir={tmp_path / 'second'}", "total_steps=80", "eval.interval=80"],
        tmp_path,
    )
    assert "reusing the cached pre-training" in second.stderr + second.stdout
    assert list((tmp_path / "cache").glob("*.pt")) == [cached]
    (start,) = yaml.safe_load((run_dir / "provenance.yaml").read_text())
    assert start["network"] == {
        "file": str(cached),
        "sha256": published.sha256_file(cached),
        "published": None,
    }

    # a published copy of it, by short name: no pre-training, and the run records it
    folder = tmp_path / "pretrained"
    published.publish(cached, folder, "Pong_test_s0", {"command": "test"})
    monkeypatch.setenv(published.PUBLISHED_ENV, str(folder))
    third = tmp_path / "third"
    run_train(
        [*common, f"run_dir={third}", "total_steps=80", "eval.interval=80"]
        + ["pretrain.checkpoint=Pong_test_s0"],
        tmp_path,
    )
    (start,) = yaml.safe_load((third / "provenance.yaml").read_text())
    assert start["network"]["published"] == "Pong_test_s0"
    assert start["network"]["sha256"] == published.sha256_file(folder / "Pong_test_s0.pt")
    assert list((tmp_path / "cache").glob("*.pt")) == [cached]
