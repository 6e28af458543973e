"""Where the demonstrations come from (``demos.source``): the public files or a Minari dataset.

Pre-training and the SIL memory call :func:`load_demo_source` and get
:class:`~torchrl_saev.data.AtariHumanDemos` rows either way (``data``, ``frame_stacks``,
``returns``, ``episode_ids``), so nothing downstream depends on the source.
"""

from __future__ import annotations

import os
from collections.abc import Iterable

from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.data.human_demos import AtariHumanDemos
from torchrl_saev.data.minari_demos import MINARI_PREFIX, load_minari_demos


def parse_source(source: str | None) -> str | None:
    """The Minari dataset id of ``source`` (``"minari:<dataset id>"``), or None for the
    public ``.pkl``/``.h5`` files (``None`` or empty).

    Raises:
        DemoDataError: any other value, naming it.
    """
    if source is None or not str(source).strip():
        return None
    text = str(source).strip()
    dataset_id = text.removeprefix(MINARI_PREFIX).strip()
    if not text.startswith(MINARI_PREFIX) or not dataset_id:
        raise DemoDataError(
            f"demos.source={source!r}: expected null (the public files) or "
            f"{MINARI_PREFIX}<dataset id> (a local Minari dataset)"
        )
    return dataset_id


def canonical_source(source: str | None) -> str | None:
    """``source`` as one spelling (``minari:<id>``, or None for the default), so that two
    spellings of one source give one pre-training cache key."""
    dataset_id = parse_source(source)
    return None if dataset_id is None else f"{MINARI_PREFIX}{dataset_id}"


def load_demo_source(
    source: str | None,
    game: str,
    *,
    episodes: Iterable[int] | None = None,
    root: str | os.PathLike | None = None,
    download: bool = False,
    verify: bool = True,
    cache_dir: str | os.PathLike | None = None,
) -> AtariHumanDemos:
    """The demonstrations of ``game`` from ``source`` (see :func:`parse_source`).

    ``root``, ``download``, ``verify`` and ``cache_dir`` are those of the public files
    (:class:`AtariHumanDemos`); a Minari dataset is read from Minari's datasets root
    (``$MINARI_DATASETS_PATH``, default ``~/.minari/datasets``) and never downloaded.
    ``episodes`` are ``demo.db`` ids, which an export keeps (Minari's episode indices
    for a dataset made elsewhere).
    """
    dataset_id = parse_source(source)
    if dataset_id is not None:
        return load_minari_demos(dataset_id, game, episodes=episodes)
    return AtariHumanDemos(
        game,
        root=root,
        download=download,
        episodes=episodes,
        verify=verify,
        cache_dir=cache_dir,
    )
