"""Adds the digest of its content to each published network that lacks one, weights unchanged.

The published networks in ``docs/results/pretrained/`` were written before the library
recorded in each network file the sha256 of its content
(:mod:`torchrl_saev.artefacts.checkpoint_digest`). For every network its manifest lists,
this checks the file's sha256 against the manifest (a mismatch stops everything before
any file is written), saves the same content again with the digest added, reads it back
and checks that every tensor is the same bit for bit, then updates the entry: ``sha256``
and ``size_bytes`` of the new file, ``content_sha256``, and ``sha256_before_digest``, the
sha256 that the ``provenance.yaml`` of the runs started from the old file records. A
network that carries a digest already is left as it is. Usage::

    python tools/add_content_digest.py [docs/results/pretrained]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.artefacts.checkpoint_digest import DIGEST_KEY, read_verified, save_with_digest
from torchrl_saev.pretraining import published

DEFAULT_FOLDER = Path(__file__).resolve().parents[1] / "docs" / "results" / "pretrained"


def unchanged_problem(before: dict, after: dict) -> str | None:
    """What differs between the content ``before`` and ``after`` the rewrite, if anything."""
    if set(after) - {DIGEST_KEY} != set(before):
        return f"entries {sorted(before)} became {sorted(after)}"
    for name, tensor in before["network"].items():
        again = after["network"][name]
        if again.dtype != tensor.dtype or not torch.equal(again, tensor):
            return f"tensor {name} changed"
    changed = [k for k in before if k != "network" and after[k] != before[k]]
    return f"entries {changed} changed" if changed else None


def add_digest(folder: Path, name: str, entry: dict) -> str:
    """Rewrites the network ``name`` of ``folder`` with its digest; what was done."""
    file = folder / entry["file"]
    before = load_checkpoint(file)
    if DIGEST_KEY in before:
        return f"{name}: carries a digest already, left as it is"
    old_sha256 = entry["sha256"]
    digest = save_with_digest(before, file)
    problem = unchanged_problem(before, read_verified(file))
    if problem is not None:
        raise RuntimeError(f"{file}: {problem} in the rewrite")
    published.update_entry(
        folder,
        name,
        {
            "size_bytes": file.stat().st_size,
            "sha256": published.sha256_file(file),
            DIGEST_KEY: digest,
            "sha256_before_digest": old_sha256,
        },
    )
    return f"{name}: {DIGEST_KEY} {digest[:16]}..., sha256 {old_sha256[:16]}... -> new file"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", type=Path, default=DEFAULT_FOLDER)
    folder = parser.parse_args(argv).folder
    entries = published.read_manifest(folder)
    problems = {n: published.digest_problem(folder / e["file"]) for n, e in entries.items()}
    wrong = [f"{folder / entries[n]['file']} {p}" for n, p in problems.items() if p]
    if wrong:
        print("\n".join(wrong), file=sys.stderr)
        return 1
    for name, entry in entries.items():
        print(add_digest(folder, name, entry))
    return 0


if __name__ == "__main__":
    sys.exit(main())
