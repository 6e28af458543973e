"""The non-expert human demonstrations the paper pre-trains on, as a TensorDict."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import torch
from tensordict import MemoryMappedTensor, TensorDict

from torchrl_saev.data.cache import (
    DemoEpisode,
    Skipped,
    cache_key,
    open_cache,
)
from torchrl_saev.data.download import DEFAULT_URL, download_demos
from torchrl_saev.data.episode import episode_rows, read_episode
from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.data.layout import (
    DEMO_DB,
    DemoRecord,
    EpisodeFiles,
    default_root,
    episode_files,
    game_folder,
    read_demo_db,
    select_records,
)
from torchrl_saev.data.manifest import require_pinned
from torchrl_saev.data.unpickler import UnsafePickleError
from torchrl_saev.envs.frames import DEMO_SIZE, resize_to_input
from torchrl_saev.envs.games import resolve_game
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.settings.user_cache import user_cache_root

#: The demonstration ids of the paper's Table 1.
PAPER_EPISODES: dict[str, range] = {"MsPacman": range(1, 9), "Pong": range(1, 7)}
#: Environment variable naming the memory-map cache folder.
CACHE_ENV = "TORCHRL_SAEV_DEMO_CACHE"

_COLUMN_KEYS = ("reward", "terminated", "done")


def default_cache_dir() -> Path:
    """``$TORCHRL_SAEV_DEMO_CACHE``, else ``memmap`` under :func:`user_cache_root`; never
    inside the data root, which may be a shared, read-only copy or a user's recordings; the
    cache key covers the files read from it."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env).expanduser()
    return user_cache_root() / "memmap"


class AtariHumanDemos:
    r"""Human demonstrations of one game, one row per stored state, memory-mapped.

    Reads the layout of github.com/gabrieledcjr/atari_human_demo (see
    :mod:`torchrl_saev.data.layout`). Rows follow TorchRL's order: ``pixels``
    is the state's single frame and ``action`` the action the human took in it,
    ``reward``/``terminated``/``done`` what that action led to (TorchRL's
    ``"next"`` entries, kept at the top level), so ``(frame_stacks(i),
    action[i])`` is a supervised pair and :meth:`returns` the return from it:

    ================  ==========  =========  ==============================================
    key               shape       dtype      meaning
    ================  ==========  =========  ==============================================
    ``pixels``        [N, 84, 84] uint8      the state's frame
    ``action``        [N]         int64      index into the minimal action set
    ``reward``        [N, 1]      float32    raw game points of ``action``
    ``terminated``    [N, 1]      bool       ``action`` lost a life or ended the game
    ``done``          [N, 1]      bool       ``action`` ended the game (or the recording)
    ``lives``         [N]         int64      lives shown in the state
    ``episode``       [N]         int64      demo id (``demo.db`` id)
    ``step``          [N]         int64      row index within the episode
    ``mask``          [N]         bool       a real decision of the player (see below)
    ================  ==========  =========  ==============================================

    ``reward``, ``terminated`` and ``done`` carry the trailing 1 TorchRL's
    value functions and :mod:`torchrl_saev.functional` expect; ``action`` has
    none, like the samples of a Categorical policy. ``mask`` is False where the
    row is not a decision: the recorder's reset fill (it stored the first frame
    of every segment 4 times; only the last copy is kept as a state), the frame
    shown after a life loss or game over, and the last row. Train on
    ``mask``-ed rows only; ``len()`` counts every stored state, as the paper's
    Table 1 does.

    Episodes whose files are incomplete or inconsistent are skipped with a
    warning (``strict=False``) or raise :class:`DemoDataError` (``strict=True``);
    a ``.pkl`` that tries to run code always raises :class:`UnsafePickleError`.
    With ``verify``, the files read that the pinned manifest lists
    (:mod:`torchrl_saev.data.manifest`) must match it, else :class:`DemoDataError`;
    those not on disk are left to the incomplete-episode report.

    Args:
        game: any name :func:`~torchrl_saev.envs.games.resolve_game` accepts.
        root: folder holding ``<Game>NoFrameskip_v4/``; default
            :func:`~torchrl_saev.data.layout.default_root`.
        download: fetch missing files from ``base_url`` first.
        episodes: demo ids to load (``PAPER_EPISODES[game]`` for the paper's); all if None.
        strict: raise instead of skipping an incomplete episode.
        base_url: where ``download`` fetches from.
        cache_dir: where the decoded rows are memory-mapped; see :func:`default_cache_dir`.
        progress: show download progress bars.
        verify: check ``demo.db`` and the selected episodes' files against the pinned
            manifest (their digests are remembered, so only new or changed files are
            read); False for one's own recordings, which the manifest does not know.

    Example (with the public MsPacman files under ``root``)::

        demos = AtariHumanDemos("MsPacman", root=root, episodes=PAPER_EPISODES["MsPacman"])
        len(demos), demos.episode_ids          # 14504, (1, 2, ..., 8)
        rows = torch.nonzero(demos.data["mask"]).flatten()[:32]
        demos.frame_stacks(rows).shape         # torch.Size([32, 4, 88, 88])
        demos.data["action"][rows]             # the human's actions in those states
        demos.returns(ReturnSpace(gamma=0.99))[rows]   # their h-transformed returns
    """

    def __init__(
        self,
        game: str,
        *,
        root: str | os.PathLike | None = None,
        download: bool = False,
        episodes: Iterable[int] | None = None,
        strict: bool = False,
        base_url: str = DEFAULT_URL,
        cache_dir: str | os.PathLike | None = None,
        progress: bool = True,
        verify: bool = True,
    ) -> None:
        self.game = resolve_game(game)
        self.root = Path(root) if root is not None else default_root()
        episodes = None if episodes is None else list(episodes)
        if download:
            download_demos(
                self.game,
                self.root,
                episodes=episodes,
                base_url=base_url,
                progress=progress,
                verify=verify,
            )
        game_dir = game_folder(self.root, self.game)
        db = game_dir / DEMO_DB
        if verify:  # before reading demo.db, which names the other files
            require_pinned(self.game, game_dir, [DEMO_DB])
        records = select_records(read_demo_db(db, self.game), episodes, db)
        if verify:
            require_pinned(self.game, game_dir, [f for r in records for f in r.relative_files()])
        selected = [(r, episode_files(game_dir, r)) for r in records]
        cache_root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        folder = cache_root / self.game / cache_key(self.game, db, selected)
        cached = open_cache(folder, lambda tmp: _decode(self.game, db, selected, strict, tmp))
        self._report_skipped(cached.skipped, strict)
        self._adopt(cached.data, cached.episodes, cached.skipped)

    @classmethod
    def from_rows(
        cls,
        game: str,
        data: TensorDict,
        episodes: Sequence[DemoEpisode],
        skipped: Sequence[Skipped] = (),
    ) -> AtariHumanDemos:
        """Demonstrations decoded from another source (a Minari dataset,
        :mod:`torchrl_saev.data.minari_demos`): ``data`` holds the rows in the layout
        above and ``episodes`` their ``start:start + states`` ranges. Frame stacks and
        returns are then computed by the same code as for the public files."""
        demos = cls.__new__(cls)
        demos.game = resolve_game(game)
        demos.root = None
        demos._adopt(data, list(episodes), list(skipped))
        return demos

    def _adopt(self, data: TensorDict, episodes: list[DemoEpisode], skipped: list[Skipped]) -> None:
        self.data: TensorDict = data
        self.episodes: list[DemoEpisode] = episodes
        self._skipped = skipped
        self._segment_start = _segment_starts(data)

    def _report_skipped(self, skipped: list[Skipped], strict: bool) -> None:
        for s in skipped:
            message = _incomplete(self.game, s)
            if strict:
                raise DemoDataError(message)
            warnings.warn(f"{message}; skipping it", stacklevel=3)

    def __len__(self) -> int:
        return self.data.shape[0]

    def __getitem__(self, index) -> TensorDict:
        return self.data[index]

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(game={self.game!r}, states={len(self)}, "
            f"episodes={self.episode_ids}, skipped={[s[0] for s in self.skipped]})"
        )

    @property
    def episode_ids(self) -> tuple[int, ...]:
        """Ids of the loaded episodes."""
        return tuple(e.id for e in self.episodes)

    @property
    def skipped(self) -> list[tuple[int, str]]:
        """``(id, reason)`` of every selected episode that was left out."""
        return [(s.id, s.reason) for s in self._skipped]

    @property
    def skipped_datetimes(self) -> dict[int, str]:
        """Data folder name of every skipped id."""
        return {s.id: s.datetime for s in self._skipped}

    def segment_start(self, indices) -> torch.Tensor:
        """Row index where each row's life segment starts (int64, like ``indices``)."""
        return torch.from_numpy(self._segment_start[_as_index_array(indices, len(self))])

    def frame_stacks(self, indices, input_size: int = 88, frame_stack: int = 4) -> torch.Tensor:
        """uint8 ``[len(indices), frame_stack, input_size, input_size]`` network inputs.

        Stack ``k`` of row ``i`` holds the frames of rows ``i - frame_stack + 1 .. i``
        area-resized like the environment's (:func:`~torchrl_saev.envs.frames.resize_to_input`).
        A stack never reaches across a terminal: rows before the start of ``i``'s
        life segment (the row after the last ``terminated`` row, or the
        episode's first row) are replaced by the segment's first frame, which is
        how the environment fills its stack at a reset. On the public files this
        changes nothing for ``mask``-ed rows, whose stacks start at or after the
        reset fill.
        """
        rows = _as_index_array(indices, len(self))
        offsets = np.arange(1 - frame_stack, 1)
        sources = np.maximum(rows[:, None] + offsets, self._segment_start[rows][:, None])
        frames = self.data["pixels"][torch.from_numpy(sources.reshape(-1))].numpy()
        frames = resize_to_input(frames, input_size)
        return torch.from_numpy(
            np.ascontiguousarray(frames).reshape(len(rows), frame_stack, input_size, input_size)
        )

    def returns(self, space: ReturnSpace | None = None) -> torch.Tensor:
        r"""Monte-Carlo return of every row in the learner's ``space``, float32 ``[N, 1]``.

        Per life segment, backwards from its last step ``T`` (the row whose
        ``terminated`` is set), on the rewards as ``space`` sees them (clipped,
        shifted): :math:`G_T = h(r_T)`, :math:`G_t = h(r_t + \gamma h^{-1}(G_{t+1}))`
        with ``space``'s ``h`` (plain discounted sums when it is not transformed), by
        :meth:`~torchrl_saev.return_space.ReturnSpace.episode_returns`. Rows outside
        ``mask`` end their own one-row segment, so they get ``h(0) = 0`` and never
        leak into a neighbour's return. The default ``space`` is raw rewards and plain
        returns with gamma 0.99.
        """
        space = ReturnSpace(transformed=False) if space is None else space
        ends = self.data["terminated"] | ~self.data["mask"].unsqueeze(-1)
        return space.episode_returns(self.data["reward"], ends)


def _incomplete(game: str, skipped: Skipped) -> str:
    return f"{game} demo id {skipped.id} ({skipped.datetime}) is incomplete: {skipped.reason}"


def _as_index_array(indices, size: int) -> np.ndarray:
    if isinstance(indices, slice):
        return np.arange(size)[indices]
    rows = np.atleast_1d(np.asarray(indices, dtype=np.int64))
    if rows.ndim != 1:
        raise ValueError(f"indices must be one-dimensional, got shape {rows.shape}")
    if rows.size and (rows.min() < -size or rows.max() >= size):
        raise IndexError(f"indices must be in [-{size}, {size}), got {rows.min()}..{rows.max()}")
    return rows % size if size else rows


def _segment_starts(data: TensorDict) -> np.ndarray:
    """For each row, the first row of its life segment."""
    step = data["step"].numpy()
    terminated = data["terminated"].numpy()[:, 0]
    starts = step == 0
    starts[1:] |= terminated[:-1]
    first = np.flatnonzero(starts)
    return first[np.searchsorted(first, np.arange(len(step)), side="right") - 1]


def _decode(
    game: str,
    db: Path,
    selected: Sequence[tuple[DemoRecord, EpisodeFiles]],
    strict: bool,
    folder: Path,
) -> tuple[list[DemoEpisode], list[Skipped]]:
    """Checks every selected episode and memory-maps the good ones into ``folder``.

    Frames are appended to ``pixels.memmap`` one episode at a time, so the
    whole set is never held in memory.
    """
    episodes, skipped, columns = [], [], []
    pixels_path = folder / "pixels.memmap"
    with pixels_path.open("wb") as pixels:
        for record, files in selected:
            try:
                memory, images = read_episode(files, record, game)
            except UnsafePickleError:
                raise
            except DemoDataError as err:
                skip = Skipped(record.id, record.datetime, str(err))
                if strict:
                    raise DemoDataError(_incomplete(game, skip)) from err
                skipped.append(skip)
                continue
            rows = episode_rows(memory, images)
            rows["episode"] = np.full(len(memory), record.id, dtype=np.int64)
            columns.append(rows)
            pixels.write(np.ascontiguousarray(images).tobytes())
            start = sum(e.states for e in episodes)
            episodes.append(
                DemoEpisode(
                    record.id,
                    record.score,
                    len(memory),
                    record.duration,
                    record.datetime,
                    record.host,
                    start,
                )
            )
    if not episodes:
        reasons = "; ".join(f"id {s.id}: {s.reason}" for s in skipped) or "none selected"
        raise DemoDataError(f"{db}: no usable {game} episodes ({reasons})")
    size = sum(e.states for e in episodes)
    data = {key: torch.from_numpy(np.concatenate([c[key] for c in columns])) for key in columns[0]}
    for key in _COLUMN_KEYS:
        data[key] = data[key].unsqueeze(-1)
    data["pixels"] = MemoryMappedTensor.from_filename(
        pixels_path, dtype=torch.uint8, shape=torch.Size([size, DEMO_SIZE, DEMO_SIZE])
    )
    # pixels already live in folder, so memmap_ only writes the small columns beside them
    TensorDict(data, batch_size=[size]).memmap_(prefix=folder)
    return episodes, skipped
