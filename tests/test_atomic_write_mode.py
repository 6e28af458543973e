"""Files written atomically get the permissions a plain ``open`` gives, not mkstemp's 0600."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import torch

from torchrl_saev.artefacts.checkpoint import atomic_write, save_checkpoint


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_an_atomic_write_has_the_mode_of_a_plain_open(tmp_path):
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    written = atomic_write(tmp_path / "scores.csv", lambda f: f.write(b"step,score\n"))
    checkpoint = save_checkpoint({"step": 1, "w": torch.ones(2)}, tmp_path / "last.pt")
    assert mode(written) == mode(checkpoint) == mode(plain)
    assert mode(plain) & 0o044  # the umask this process started with lets the group read


def test_a_process_under_umask_027_writes_0640(tmp_path):
    code = (
        "import os, sys; os.umask(0o027)\n"
        "from torchrl_saev.artefacts.checkpoint import atomic_write\n"
        "atomic_write(sys.argv[1], lambda f: f.write(b'a'))\n"
    )
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "a.csv")], check=True)
    assert mode(tmp_path / "a.csv") == 0o640
