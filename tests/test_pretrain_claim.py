"""Jobs sharing the pre-training cache: an entry is pre-trained once, the others wait for
it and reuse it, and a job killed while holding the claim does not block the next one."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from torchrl_saev.pretraining.claim import claim

REPO = Path(__file__).resolve().parents[1]
DEMO_ROOT = Path(os.environ.get("TORCHRL_SAEV_DEMO_ROOT", REPO.parent / "shared/atari_human_demo"))

HOLD = """
import sys, time
from pathlib import Path
from torchrl_saev.pretraining.claim import claim
with claim(Path(sys.argv[1])):
    print("claimed", flush=True)
    if sys.argv[2] == "die":
        import os
        os._exit(0)  # as a kill: the lock goes with the process
    time.sleep(float(sys.argv[2]))
"""


def hold(entry: Path, how: str) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(entry), how], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "claimed"
    return proc


def test_a_claim_waits_for_the_holder_and_not_for_a_dead_one(tmp_path):
    entry = tmp_path / "cache" / "Pong_sl_0123.pt"
    holder = hold(entry, "2.0")
    start = time.monotonic()
    with claim(entry, poll_s=0.05):
        waited = time.monotonic() - start
    holder.wait(timeout=30)
    assert 1.0 < waited < 20.0, waited
    dead = hold(entry, "die")
    dead.wait(timeout=30)
    start = time.monotonic()
    with claim(entry, poll_s=0.05):
        assert time.monotonic() - start < 1.0


@pytest.mark.slow
@pytest.mark.skipif(
    not (DEMO_ROOT / "MsPacmanNoFrameskip_v4" / "demo.db").is_file(),
    reason=f"no MsPacman demonstrations under {DEMO_ROOT}",
)
def test_two_jobs_racing_for_one_entry_pretrain_it_once(tmp_path):
    env = dict(
        os.environ,
        PYTHONPATH=str(REPO),
        TORCHRL_SAEV_DEMO_CACHE=str(tmp_path / "memmap"),
        OMP_NUM_THREADS="1",
    )
    command = [
        sys.executable,
        "-m",
        "torchrl_saev.pretrain",
        "game=MsPacman",
        "pretrain=sl",
        "pretrain.updates=20",
        f"pretrain.cache_dir={tmp_path / 'cache'}",
        f"demos.root={DEMO_ROOT}",
        "demos.download=false",
        "demos.episodes=[5]",
        "logger.backend=",
    ]
    jobs = [
        subprocess.Popen(
            [*command, f"run_dir={tmp_path / name}"],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name in ("a", "b")
    ]
    outputs = [job.communicate(timeout=600) for job in jobs]
    assert [job.returncode for job in jobs] == [0, 0], [err[-2000:] for _, err in outputs]
    printed = {out.strip().splitlines()[-1] for out, _ in outputs}
    assert len(printed) == 1 and Path(printed.pop()).is_file()
    trained = [name for name in ("a", "b") if (tmp_path / name / "pretrain" / "last.pt").exists()]
    assert len(trained) == 1, trained  # the other job reused the winner's entry
