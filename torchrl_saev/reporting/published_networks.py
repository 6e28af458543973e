"""The published pre-trained networks on the results page: publishing one from its
pre-training run, its step-0 testing score, and the page's table of them.

    python -m torchrl_saev.reporting.results_page publish <pretrain run dir> \\
        --name MsPacman_sl_v_ae_s0 --into docs/results

writes ``docs/results/pretrained/<name>.pt`` and its manifest entry
(:func:`~torchrl_saev.pretraining.published.publish`), then plays the study's step-0 test
with it: ``eval.steps`` 25,000 agent steps on one env with sampled actions, the testing
env's seed for a run of seed 0 (``seed + 10_000``), as a run started from the network
measures it at step 0 (a transfer of all layers copies it unchanged after [SL+V] and
[SL+V+AE]).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

import torchrl_saev.pretraining.published as published
from torchrl_saev.reporting.runs import markdown_row
from torchrl_saev.training.testing_score import GymTestingPlayer, TestingScore

PRETRAINED = "pretrained"
#: the study's testing protocol (``conf/sweep/evidence.yaml``) and a seed-0 run's testing seed
STEP0_STEPS = 25_000
STEP0_SEED = 10_000


def step0_score(path: str | Path, steps: int = STEP0_STEPS, seed: int = STEP0_SEED) -> TestingScore:
    """The testing score of the policy in the checkpoint at ``path``, played as a run's
    test on one env for ``steps`` agent steps."""
    from torchrl_saev.cli.checkpoint_network import load_checkpoint_network

    loaded = load_checkpoint_network(path)
    return GymTestingPlayer(loaded.testing_env(), loaded.network, seed).play(steps)


def made_by(run_dir: Path, given: Mapping[str, str | None]) -> dict[str, Any]:
    """What made the pre-training in ``run_dir``: its first start's command, commit and
    machine from ``provenance.yaml``; ``given`` values (not None) replace them, for a run
    that predates its record.

    Raises:
        ValueError: naming what neither the record nor ``given`` says.
    """
    record = Path(run_dir) / "provenance.yaml"
    starts = yaml.safe_load(record.read_text()) if record.is_file() else None
    first = starts[0] if starts else {}
    made = {
        "command": first.get("command"),
        "commit": first.get("commit"),
        "machine": f"{first['cpus']} cores, {first['cpu']}" if "cpu" in first else None,
    }
    made.update({k: v for k, v in given.items() if v is not None})
    missing = [k for k, v in made.items() if v is None]
    if missing:
        raise ValueError(
            f"{record} does not record the pre-training's {', '.join(missing)}: give "
            + " ".join(f"--{k}" for k in missing)
        )
    return made


def publish_run(
    run_dir: Path,
    into: Path,
    name: str,
    made: Mapping[str, Any],
    test_steps: int = STEP0_STEPS,
) -> dict[str, Any]:
    """Publishes the finished pre-training of ``run_dir`` into ``<into>/pretrained`` as
    ``name`` with what ``made`` it, and records its step-0 testing score."""
    from torchrl_saev.artefacts.run_dir import RunDir

    folder = Path(into) / PRETRAINED
    entry = published.publish(RunDir(run_dir).pretrain_checkpoint, folder, name, made)
    score = step0_score(folder / entry["file"], test_steps)
    step0 = {
        "step0_score": round(score.score, 1),
        "step0_games": score.games,
        "step0_test": f"{test_steps:,} agent steps, 1 env, seed {STEP0_SEED}",
    }
    published.update_entry(folder, name, step0)
    return {**entry, **step0}


def networks_table(results: Path) -> list[str]:
    """One row per network in ``<results>/pretrained/manifest.yaml``."""
    entries = published.read_manifest(Path(results) / PRETRAINED)
    header = [
        "name",
        "game",
        "pre-training",
        "updates",
        "training accuracy",
        "step-0 score (games)",
        "wall time",
        "file",
        "size",
        "sha256",
        "machine",
        "commit",
    ]
    lines = [markdown_row(header), markdown_row(["---"] * len(header))]
    for name, e in entries.items():
        score = f"{e['step0_score']} ({e['step0_games']})" if "step0_score" in e else ""
        lines.append(
            markdown_row(
                [
                    f"`{name}`",
                    e.get("game", ""),
                    e.get("variant", ""),
                    f"{e.get('updates', 0):,}",
                    e.get("accuracy", ""),
                    score,
                    f"{e.get('wall_time_s', 0) / 60:.0f} min",
                    f"`{PRETRAINED}/{e['file']}`",
                    f"{e.get('size_bytes', 0) / 1e6:.1f} MB",
                    f"`{e.get('sha256', '')}`",
                    e.get("machine", ""),
                    str(e.get("commit", ""))[:7],
                ]
            )
        )
    return lines


def network_cell(start: Mapping[str, Any], pretrained: bool) -> str:
    """The runs table's cell for the network a run started from: the published name, or
    the file and the start of its sha256; ``none`` without pre-training."""
    if not pretrained:
        return "none"
    network = start.get("network")
    if not network:
        return "not recorded (pre-trained in the run, not published)"
    if network.get("published"):
        return f"`{network['published']}`"
    return f"{Path(network['file']).name} ({network['sha256'][:12]})"
