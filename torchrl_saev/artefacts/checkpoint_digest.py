"""A network file that carries the digest of its own content, checked wherever it is loaded.

``torch.load`` does not check a zip's CRCs: a network copied out of its folder with one
byte flipped in its weights loads, and would start a run that its record says started from
the published network. As torchvision pins a hash to each weights file, every file the
library writes for a run to start from (a pre-training's ``last.pt``, a cache entry, a
published network) records under :data:`DIGEST_KEY` the sha256 of everything else it
holds (:func:`content_digest`): each tensor as its place, dtype, shape and bytes (in the
machine's byte order: little-endian on x86 and ARM), each plain value as JSON, keys in
sorted order. The digest depends on the content alone, not on how torch laid out the zip,
so it holds for any copy of the file, wherever it sits, and for the same content saved
again; and it covers the plain values too, where a one-bit flip turns a pickled ``True``
(which heads were pre-trained) into ``False``.

:func:`digest_problem` tells a changed or torn file from a good one; :func:`read_verified`
loads a file and refuses it on either, naming it.

**A file without a digest** (one written before the library recorded it, or a user's own
state dict) is read as before, with torch's own checks only, and named in a warning
(:func:`check_digest`). There is no warning where something else vouches for its bytes:
the manifest of a published networks' folder beside it lists its sha256 (the caller checks
that and passes ``vouched``), or it is a training checkpoint (it records its ``step``):
the run writes it and reads it back, and no run starts from it.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Mapping
from typing import Any

import torch

from torchrl_saev.artefacts.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

#: the entry of a checkpoint that holds the sha256 of the rest of it
DIGEST_KEY = "content_sha256"


def _feed(digest, value: Any) -> None:
    if isinstance(value, torch.Tensor):
        tensor = value.detach().cpu().contiguous()
        digest.update(f"tensor {tensor.dtype} {tuple(tensor.shape)}\n".encode())
        digest.update(tensor.reshape(-1).view(torch.uint8).numpy())
    elif isinstance(value, Mapping):
        digest.update(f"dict {len(value)}\n".encode())
        for key in sorted(value, key=repr):  # the optimizer's state has int keys
            digest.update(f"{key!r}\n".encode())
            _feed(digest, value[key])
    elif isinstance(value, list | tuple):
        digest.update(f"{type(value).__name__} {len(value)}\n".encode())
        for item in value:
            _feed(digest, item)
    elif value is None or isinstance(value, bool | int | float | str):
        digest.update(f"{json.dumps(value)}\n".encode())
    else:  # what else torch.load(weights_only=True) reads (a dtype, a device) has a stable repr
        digest.update(f"{type(value).__qualname__} {value!r}\n".encode())


def content_digest(state: Mapping[str, Any]) -> str:
    """The sha256 (hex) of every entry of ``state`` but :data:`DIGEST_KEY`.

    Examples:
        >>> import torch
        >>> state = {"network": {"w": torch.zeros(2)}, "game": "Pong"}
        >>> content_digest(state) == content_digest({"game": "Pong", **state})
        True
        >>> content_digest(state) == content_digest({**state, "network": {"w": torch.ones(2)}})
        False
    """
    digest = hashlib.sha256()
    _feed(digest, {k: v for k, v in state.items() if k != DIGEST_KEY})
    return digest.hexdigest()


def save_with_digest(state: Mapping[str, Any], path: str | os.PathLike) -> str:
    """Saves ``state`` atomically to ``path`` with its :func:`content_digest` under
    :data:`DIGEST_KEY`; returns the digest."""
    digest = content_digest(state)
    save_checkpoint({**state, DIGEST_KEY: digest}, path)
    return digest


def digest_problem(state: Mapping[str, Any]) -> str | None:
    """Why the content of ``state`` is not the one its digest records, or None (also for a
    state without a digest), phrased to follow the file's name."""
    if DIGEST_KEY not in state:
        return None
    recorded, found = str(state[DIGEST_KEY]), content_digest(state)
    if recorded == found:
        return None
    return (
        f"records the content sha256 {recorded[:16]}..., its content hashes to "
        f"{found[:16]}... (a changed or torn copy: fetch or make the file again)"
    )


def check_digest(state: Mapping[str, Any], path: str | os.PathLike, *, vouched: bool) -> str | None:
    """:func:`digest_problem` of the file ``path`` loaded as ``state``; warns naming the
    file when it carries no digest, unless ``vouched`` (its manifest's sha256 matched) or
    it is a training checkpoint."""
    if DIGEST_KEY not in state and not vouched and "step" not in state:
        warnings.warn(
            f"{path} records no digest of its content (written by an older version, or "
            "not by torchrl_saev): a changed or torn copy of it cannot be told from a good "
            "one",
            stacklevel=3,
        )
    return digest_problem(state)


def read_verified(path: str | os.PathLike, *, vouched: bool = False) -> dict:
    """The checkpoint at ``path``, its digest checked (:func:`check_digest`).

    Raises:
        CheckpointError: the file is missing, cannot be read (a truncated zip, not a
            torch file), or its content is not the one its digest records; the message
            names the file.
    """
    state = load_checkpoint(path)
    if not isinstance(state, dict):
        raise CheckpointError(f"{path} holds a {type(state).__name__}, not a checkpoint dict")
    problem = check_digest(state, path, vouched=vouched)
    if problem is not None:
        raise CheckpointError(f"{path} {problem}")
    return state
