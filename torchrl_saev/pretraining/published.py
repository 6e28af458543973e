"""The study's published pre-trained networks: their weights and the manifest beside them.

What a user starts from after a pre-training is its A3C network; the decoder and Adam's
state only matter to continue pre-training, and triple the file. :func:`publish` writes
the network alone (conv1-3, fc1, fc2, fc3) with what transfer and the checks read (game,
input shape, which heads were trained, the return space the value head learned, the
cache key), and lists it in ``manifest.yaml`` beside it under a short name
(``MsPacman_sl_v_ae_s0``): what made it, its size and sha256. The study's networks are in
the repository's ``docs/results/pretrained/``, outside the wheel; for an installed
package ``$TORCHRL_SAEV_PRETRAINED`` names a copy of that folder.

``pretrain.checkpoint=``, ``play`` and ``inspect`` take a short name or a file. A file
that a manifest lists is refused when its sha256 is not the listed one
(:func:`digest_problem`): a torn download or a changed copy would otherwise start a run
that the page says started from the published network. The file itself carries the
digest of its content too (:mod:`~torchrl_saev.artefacts.checkpoint_digest`), listed as
``content_sha256``, so a copy outside the folder is checked wherever it sits. An entry's
``sha256_before_digest`` is the sha256 of its file as first published, without the
digest: the one that the ``provenance.yaml`` of a run started from that file records.
Its content, and so its ``content_sha256``, is the same.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from torchrl_saev.artefacts.checkpoint import CheckpointError, atomic_write
from torchrl_saev.artefacts.checkpoint_digest import DIGEST_KEY, read_verified, save_with_digest
from torchrl_saev.pretraining.config import key_digest

MANIFEST = "manifest.yaml"
#: names the folder of published networks (default: the checkout's docs/results/pretrained)
PUBLISHED_ENV = "TORCHRL_SAEV_PRETRAINED"
#: a pre-training checkpoint's entries that a published network keeps
KEPT = (
    "network",
    "game",
    "num_actions",
    "input_size",
    "frame_stack",
    "pretrain",
    "return_space",
    "key",
    "update",
    "wall_time",
    "config",
)


def published_dir() -> Path:
    """``$TORCHRL_SAEV_PRETRAINED``, else the checkout's ``docs/results/pretrained``."""
    env = os.environ.get(PUBLISHED_ENV)
    if env:
        return Path(env).expanduser()
    return Path(__file__).resolve().parents[2] / "docs" / "results" / "pretrained"


def read_manifest(directory: str | os.PathLike) -> dict[str, dict[str, Any]]:
    """The entries of ``<directory>/manifest.yaml`` by short name (none without one).

    Raises:
        CheckpointError: the manifest is not a YAML mapping of entries naming their file.
    """
    path = Path(directory) / MANIFEST
    if not path.is_file():
        return {}
    try:
        entries = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise CheckpointError(f"{path}: cannot parse YAML ({err})") from None
    bad = [
        name
        for name, entry in (entries.items() if isinstance(entries, dict) else [])
        if not isinstance(entry, dict) or not isinstance(entry.get("file"), str)
    ]
    if not isinstance(entries, dict) or bad:
        raise CheckpointError(
            f"{path}: expected a mapping of short names to entries with a 'file'"
            + (f" (not so: {', '.join(map(str, bad))})" if bad else "")
        )
    return entries


def resolve(value: str | os.PathLike) -> Path:
    """The file ``value`` names: itself when it exists, else the published network of that
    short name, else ``value`` as a path (that callers report missing, with
    :func:`missing_message`)."""
    path = Path(value).expanduser()
    if path.exists():
        return path
    entry = read_manifest(published_dir()).get(str(value))
    return published_dir() / entry["file"] if entry else path


def missing_message(value: str | os.PathLike) -> str:
    """``value`` is neither a file nor a published network: the names there are."""
    names = sorted(read_manifest(published_dir()))
    published = ", ".join(names) if names else f"none in {published_dir()}"
    return f"no such file, nor a published network (published: {published})"


def sha256_file(path: str | os.PathLike) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def listing(path: str | os.PathLike) -> tuple[str, dict[str, Any]] | None:
    """``(short name, entry)`` of the manifest beside ``path`` that lists its file name."""
    path = Path(path)
    for name, entry in read_manifest(path.parent).items():
        if entry["file"] == path.name:
            return name, entry
    return None


def digest_problem(path: str | os.PathLike) -> str | None:
    """Why the published network at ``path`` is not the one its manifest lists, or None
    (also for a file no manifest lists: a user's own pre-training)."""
    listed = listing(path)
    if listed is None:
        return None
    name, entry = listed
    found = sha256_file(path)
    if found != entry.get("sha256"):
        return (
            f"has sha256 {found[:16]}..., {Path(path).parent / MANIFEST} lists "
            f"{str(entry.get('sha256'))[:16]}... for {name} (a changed or torn copy: "
            "fetch the file again)"
        )
    return None


def network_record(path: str | os.PathLike) -> dict[str, Any]:
    """What a run's ``provenance.yaml`` says of the network it started from: its file,
    sha256 and, when published, its short name."""
    listed = listing(path)
    return {
        "file": str(path),
        "sha256": sha256_file(path),
        "published": None if listed is None else listed[0],
    }


def _finished(state: Mapping[str, Any], source: Path) -> None:
    updates = state.get("pretrain", {}).get("updates")
    if updates is not None and state.get("update") != updates:
        raise CheckpointError(
            f"{source}: {state.get('update')} of its {updates} updates done; publish a "
            "finished pre-training"
        )
    missing = [k for k in ("network", "game", "pretrain", "key") if k not in state]
    if missing:
        raise CheckpointError(f"{source}: not a pre-training checkpoint (no {', '.join(missing)})")


def publish(
    source: str | os.PathLike, into: str | os.PathLike, name: str, made: Mapping[str, Any]
) -> dict[str, Any]:
    """Writes the network of the finished pre-training checkpoint ``source`` (its digest
    checked) to ``<into>/<name>.pt`` with the digest of its content, and lists it in
    ``<into>/manifest.yaml`` as ``name``.

    Args:
        source: a pre-training's ``last.pt`` or cache entry.
        into: the folder of published networks.
        name: its short name, e.g. ``"MsPacman_sl_v_ae_s0"``.
        made: what made it, recorded as given (``accuracy``, ``command``, ``commit``,
            ``machine``, ...).

    Returns:
        The manifest entry.
    """
    source = Path(source)
    state = read_verified(source)
    _finished(state, source)
    into = Path(into)
    file = into / f"{name}.pt"
    digest = save_with_digest({k: state[k] for k in KEPT if k in state}, file)
    entry = {
        "file": file.name,
        "game": state["game"],
        "variant": state["pretrain"].get("label") or state["pretrain"]["name"],
        "pretraining": state["pretrain"]["name"],
        "updates": int(state["update"]),
        "cache_key": key_digest(state["key"]),
        "return_space": state.get("return_space"),
        "wall_time_s": round(float(state.get("wall_time", 0.0))),
        **made,
        "size_bytes": file.stat().st_size,
        "sha256": sha256_file(file),
        DIGEST_KEY: digest,
    }
    update_entry(into, name, entry)
    return entry


def update_entry(into: str | os.PathLike, name: str, values: Mapping[str, Any]) -> None:
    """Sets ``values`` in the manifest entry ``name`` (creating it), atomically."""
    entries = read_manifest(into)
    entries[name] = {**entries.get(name, {}), **values}
    text = yaml.safe_dump(entries, sort_keys=False).encode()
    atomic_write(Path(into) / MANIFEST, lambda f: f.write(text))
