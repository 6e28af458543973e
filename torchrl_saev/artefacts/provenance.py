"""Where and from what code a run ran: one entry per start in ``<run_dir>/provenance.yaml``.

A published number must name the commit and the machine that made it; a resumed run
may continue on another machine or commit, so every start is recorded.
"""

from __future__ import annotations

import datetime
import os
import platform
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

from torchrl_saev.artefacts.checkpoint import atomic_write


def _git(*args: str) -> str | None:
    # the package's own checkout, if it runs from one (not the caller's working directory)
    root = Path(__file__).resolve().parents[2]
    try:
        out = subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def code_commit() -> dict[str, Any]:
    """The commit of the checkout the package runs from, and whether its tracked files
    differ from it; ``None`` for an installed package outside a checkout."""
    commit = _git("rev-parse", "HEAD")
    if commit is None:
        return {"commit": None, "modified": None}
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"commit": commit, "modified": bool(status)}


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _command() -> str:
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    program = f"python -m {spec.name}" if spec is not None else Path(sys.argv[0]).name
    return " ".join([program, *sys.argv[1:]])


def provenance() -> dict[str, Any]:
    """This process: time, command, code, machine and library versions."""
    import tensordict
    import torch
    import torchrl

    from torchrl_saev import __version__

    return {
        "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": _command(),
        **code_commit(),
        "version": __version__,
        "host": socket.gethostname(),
        "cpus": os.cpu_count(),
        "cpu": _cpu_model(),
        "cuda": torch.cuda.get_device_name() if torch.cuda.is_available() else None,
        "python": platform.python_version(),
        "torch": str(torch.__version__),  # a TorchVersion, which YAML cannot write
        "torchrl": torchrl.__version__,
        "tensordict": tensordict.__version__,
    }


def record_start(path: Path) -> dict[str, Any]:
    """Appends this start's :func:`provenance` to the YAML list at ``path``."""
    entries = yaml.safe_load(path.read_text()) if path.exists() else None
    entry = provenance()
    text = yaml.safe_dump([*(entries or []), entry], sort_keys=False).encode()
    atomic_write(path, lambda f: f.write(text))
    return entry


def record_network(path: Path, network: dict[str, Any]) -> None:
    """Adds ``network`` (the pre-trained network this start transferred from: its file,
    sha256 and published name) to the last entry of the YAML list at ``path``."""
    entries = yaml.safe_load(path.read_text()) if path.exists() else None
    if not entries:
        raise ValueError(f"{path}: no start recorded to add the network to")
    entries[-1]["network"] = network
    text = yaml.safe_dump(entries, sort_keys=False).encode()
    atomic_write(path, lambda f: f.write(text))
