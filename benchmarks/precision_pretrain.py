"""What ``precision=bf16`` changes in a whole pre-training; prints one JSON object.

The same pre-training (default [SL+V], 20,000 updates, seed 0 on Pong's demonstrations) in
fp32 and in bf16, one after the other, each into an empty cache: per precision, the final
training accuracy and loss terms (means of the last 1,000 logged updates, as the results
page's pre-training rows), the wall time and updates/s, and the step-0 testing score of the
network on the study's protocol (25,000 agent steps on one env, a seed-0 run's testing seed),
as ``results_page publish`` measures it; then bf16's differences from fp32.

It builds the job as ``python -m torchrl_saev.pretrain`` does, without that command's device
check, so bf16 runs on a CPU without bf16 units too (emulated: slower, the same arithmetic);
its updates/s then say nothing of bf16 hardware (``cpu_bf16_units`` says which it was). A
pre-training's result does not depend on the machine's load; its wall time does.

Usage: ``python benchmarks/precision_pretrain.py --demo-root DIR [--game Pong]
[--pretrain sl_v] [--updates 20000] [--out DIR]``
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from hydra import compose, initialize_config_dir
from precision import cpu_facts  # benchmarks/ is on sys.path: it is this script's directory

from torchrl_saev.models.precision import PRECISIONS
from torchrl_saev.pretrain import pretrain_job
from torchrl_saev.pretraining.cache import run_pretraining
from torchrl_saev.reporting.published_networks import STEP0_STEPS, step0_score
from torchrl_saev.reporting.results_page import pretrain_row
from torchrl_saev.settings.packaged_conf import conf_dir


def pretrained(run_dir: Path, overrides: list[str], precision: str, test_steps: int) -> dict:
    """Pre-trains ``overrides`` in ``precision`` into ``run_dir`` (its own cache), then
    measures it."""
    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        cfg = compose(
            "config",
            overrides=[
                *overrides,
                f"precision={precision}",
                f"run_dir={run_dir}",
                f"pretrain.cache_dir={run_dir / 'cache'}",
            ],
        )
    start = time.perf_counter()
    path = run_pretraining(pretrain_job(cfg))
    wall = time.perf_counter() - start
    row = pretrain_row(run_dir)
    score = step0_score(path, test_steps)
    return {
        "accuracy": row["accuracy"],
        "losses": row["losses"],
        "updates": row["updates"],
        "wall_s": round(wall, 1),
        "updates_per_s": round(row["updates"] / wall, 2),
        "step0_score": round(score.score, 2),
        "step0_games": score.games,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demo-root", default=os.environ.get("TORCHRL_SAEV_DEMO_ROOT"))
    parser.add_argument("--game", default="Pong")
    parser.add_argument("--pretrain", default="sl_v", help="a conf/pretrain option")
    parser.add_argument("--updates", type=int, default=20_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--test-steps", type=int, default=STEP0_STEPS)
    parser.add_argument("--out", type=Path, help="keep the runs here (default: a temp dir)")
    args = parser.parse_args()
    if not args.demo_root:
        raise SystemExit("give --demo-root or set TORCHRL_SAEV_DEMO_ROOT")
    overrides = [
        f"game={args.game}",
        f"pretrain={args.pretrain}",
        f"pretrain.updates={args.updates}",
        f"seed={args.seed}",
        f"demos.root={args.demo_root}",
        "demos.download=false",
    ]
    result = {
        **cpu_facts(),
        "overrides": overrides,
        "step0_test": f"{args.test_steps:,} agent steps, 1 env",
    }
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        for precision in PRECISIONS:
            result[precision] = pretrained(out / precision, overrides, precision, args.test_steps)
    fp32, bf16 = result["fp32"], result["bf16"]
    result["bf16_minus_fp32"] = {
        "accuracy": round(bf16["accuracy"] - fp32["accuracy"], 4),
        "step0_score": round(bf16["step0_score"] - fp32["step0_score"], 2),
    }
    result["bf16_vs_fp32_updates_per_s"] = round(bf16["updates_per_s"] / fp32["updates_per_s"], 3)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
