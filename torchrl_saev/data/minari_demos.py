"""The demonstrations as a Minari dataset (https://minari.farama.org), out and in.

:func:`export_minari` writes loaded demonstrations (:class:`AtariHumanDemos`) as a local
Minari dataset; :func:`load_minari_demos` reads one back, or one made elsewhere, into the
rows of :class:`AtariHumanDemos`, so that pre-training and the SIL memory take either.
Both need the ``minari`` extra (``pip install 'torchrl_saev[minari]'``).

One Minari episode per demonstration episode (a game, or the recording until it stopped).
An episode of ``N`` rows is ``N - 1`` steps: ``observations`` are the ``N`` frames,
``actions`` and ``rewards`` those of the first ``N - 1`` rows (the last row is the final
frame, from which nothing was played), ``terminations`` is set on the last step when the
game ended there and ``truncations`` when the recording stopped first. What Minari has no
field for is in ``infos``, one entry per frame like the reset and step infos of
gymnasium's ALE envs: ``lives``, ``terminal`` (the frame follows a life loss or the
game's end: where the env's episodic life ends a segment) and ``mask`` (the frame is a
decision of the player, see :class:`AtariHumanDemos`). The dataset's metadata holds the
source under ``"torchrl_saev"``: the upstream repository and pinned commit, the episodes'
``demo.db`` ids, datetimes and scores, and the frame pipeline.

Frames are stored as uint8 ``[1, 84, 84]``: Minari 0.5 stores a uint8 observation space
of ``[H >= 32, W >= 32(, C)]`` as JPEG, which changes pixels; a leading channel of 1
keeps them raw, bit for bit (TorchRL's ``MinariExperienceReplay`` reads them as ``[1, 84,
84]``). A dataset made elsewhere may hold ``[84, 84]`` or ``[84, 84, 1]`` grey frames (it
then reads back what its JPEG kept); other shapes are refused, since the network's input
is built from the env's 84x84 grey frames.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import shutil
import warnings
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from torchrl_saev.data.cache import DemoEpisode, Skipped
from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.data.human_demos import AtariHumanDemos
from torchrl_saev.data.manifest import MANIFEST_PATH, pinned_manifest
from torchrl_saev.envs.frames import DEMO_SIZE
from torchrl_saev.envs.games import UnknownGameError, gym_id, minimal_action_set, resolve_game

#: What ``demos.source`` starts with for a Minari dataset: ``minari:<dataset id>``.
MINARI_PREFIX = "minari:"
EXTRA_HINT = "pip install 'torchrl_saev[minari]'"
#: Minari's variable naming the datasets root (default ``~/.minari/datasets``).
DATASETS_ENV = "MINARI_DATASETS_PATH"
#: The metadata key of what this module writes; bump ``format`` when its meaning changes.
METADATA_KEY = "torchrl_saev"
FORMAT = 1
STORED_SHAPE = (1, DEMO_SIZE, DEMO_SIZE)
#: Observation shapes read as the env's 84x84 grey frames.
GREY_SHAPES = ((DEMO_SIZE, DEMO_SIZE), STORED_SHAPE, (DEMO_SIZE, DEMO_SIZE, 1))
FRAME_PIPELINE = (
    "<Game>NoFrameskip-v4 (frameskip 1, no sticky actions, minimal "
    "action set); each frame: pixel-wise max of the last two RGB frames of 4 repeats of "
    "the action, OpenCV RGB2GRAY, INTER_AREA resize to 84x84, uint8, stored [1, 84, 84]; "
    "the recorder stored the first frame of every life segment 4 times (infos/mask is "
    "False on all but the last copy); torchrl_saev.envs.frames"
)


class MinariDemoError(DemoDataError):
    """A Minari dataset that cannot be read or written as demonstrations (or no minari)."""


def import_minari():
    """The ``minari`` module, or :class:`MinariDemoError` naming the extra to install."""
    try:
        import minari
    except ImportError:
        raise MinariDemoError(
            f"Minari datasets need the minari package, which is not installed: {EXTRA_HINT}"
        ) from None
    return minari


def default_dataset_id(game: str) -> str:
    """``atari_human_demo/<game>/human-v0``, e.g. ``atari_human_demo/pong/human-v0``."""
    return f"atari_human_demo/{resolve_game(game).lower()}/human-v0"


@contextlib.contextmanager
def datasets_path(root: str | os.PathLike | None) -> Iterator[None]:
    """Points Minari at ``root`` meanwhile (Minari reads only :data:`DATASETS_ENV`);
    ``None`` leaves it where it is."""
    if root is None:
        yield
        return
    previous = os.environ.get(DATASETS_ENV)
    os.environ[DATASETS_ENV] = str(Path(root).expanduser())
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop(DATASETS_ENV, None)
        else:
            os.environ[DATASETS_ENV] = previous


# ---------------------------------------------------------------------------- export


def export_minari(
    demos: AtariHumanDemos,
    dataset_id: str | None = None,
    *,
    minari_root: str | os.PathLike | None = None,
    verified: bool = True,
    force: bool = False,
) -> Path:
    """Writes ``demos`` as the local Minari dataset ``dataset_id`` and returns its folder.

    Args:
        demos: the demonstrations, e.g. ``AtariHumanDemos("Pong", episodes=...)``.
        dataset_id: default :func:`default_dataset_id`.
        minari_root: Minari's datasets root; default ``$MINARI_DATASETS_PATH`` or
            ``~/.minari/datasets``.
        verified: ``demos`` were checked against the pinned manifest, so the metadata
            names the upstream commit (else the folder they were read from).
        force: replace a dataset of that id; without it an existing one is an error.
    """
    minari = import_minari()
    from minari.storage import get_dataset_path

    dataset_id = dataset_id or default_dataset_id(demos.game)
    with datasets_path(minari_root):
        path = Path(get_dataset_path(dataset_id))
        if path.exists():
            if not force:
                raise MinariDemoError(
                    f"Minari dataset {dataset_id} already exists at {path}; "
                    "choose another --dataset-id or pass --force to replace it"
                )
            shutil.rmtree(path)
        try:
            _write(minari, demos, dataset_id, verified)
        except BaseException:
            # Minari refuses to write over a dataset, so a half-written one would block
            # the next try
            shutil.rmtree(path, ignore_errors=True)
            raise
    return path


def _write(minari, demos: AtariHumanDemos, dataset_id: str, verified: bool) -> None:
    import gymnasium as gym

    game = demos.game
    spec = gym.spec(gym_id(game))
    if verified:
        permalink = _permalink()
        description = f"Non-expert human demonstrations of {game} (de la Cruz, Du and Taylor, 2019)"
    else:
        permalink, description = None, f"Human demonstrations of {game} from {demos.root}"
    with warnings.catch_warnings():
        # the recordings' authors are not in the source's metadata, nor one's own code
        warnings.filterwarnings(
            "ignore", message=r"`(author|author_email|code_permalink)` is set to None"
        )
        dataset = minari.create_dataset_from_buffers(
            dataset_id,
            [],
            env=spec,
            eval_env=spec,
            observation_space=gym.spaces.Box(0, 255, STORED_SHAPE, np.uint8),
            action_space=gym.spaces.Discrete(len(minimal_action_set(game))),
            algorithm_name="human",
            code_permalink=permalink,
            description=f"{description}, exported by torchrl_saev. Frames: {FRAME_PIPELINE}.",
        )
    # a generator: Minari writes each episode as it comes, so one is in memory at a time
    dataset.storage.update_episodes(_episode_buffer(demos, e) for e in demos.episodes)
    dataset.storage.update_metadata({METADATA_KEY: _source_metadata(demos, verified)})


def _permalink() -> str:
    manifest = pinned_manifest()
    return f"{_repository()}/tree/{manifest.commit}"


def _repository() -> str:
    # Manifest does not keep the repository field; the file does
    return json.loads(MANIFEST_PATH.read_text())["repository"]


def _source_metadata(demos: AtariHumanDemos, verified: bool) -> dict[str, Any]:
    source: dict[str, Any] = {"verified": verified}
    if verified:
        source |= {"repository": _repository(), "commit": pinned_manifest().commit}
    else:
        source["root"] = str(demos.root)
    return {
        "format": FORMAT,
        "game": demos.game,
        "source": source,
        # the Minari episodes in order; start is left out, it depends on the selection
        "episodes": [
            {k: v for k, v in dataclasses.asdict(e).items() if k != "start"} for e in demos.episodes
        ],
        "skipped": [
            {"id": i, "datetime": demos.skipped_datetimes[i], "reason": reason}
            for i, reason in demos.skipped
        ],
        "frame_pipeline": FRAME_PIPELINE,
    }


def _episode_buffer(demos: AtariHumanDemos, episode: DemoEpisode):
    from minari.data_collector import EpisodeBuffer

    rows = demos.data[episode.start : episode.start + episode.states]
    col = {key: rows[key].numpy() for key in rows.keys()}
    _check_exportable(demos.game, episode, col)
    steps = episode.states - 1
    terminated = col["terminated"][:, 0]
    game_over = bool(terminated[steps - 1])
    return EpisodeBuffer(
        # one array, not a list of frames: Minari would JPEG-encode a list of 2-D frames
        observations=np.ascontiguousarray(col["pixels"]).reshape(-1, *STORED_SHAPE),
        actions=col["action"][:steps],
        rewards=col["reward"][:steps, 0],
        terminations=_last(steps, game_over),
        truncations=_last(steps, not game_over),
        infos={
            "lives": col["lives"],
            "terminal": np.concatenate([[False], terminated[:steps]]),
            "mask": col["mask"],
        },
    )


def _last(steps: int, value: bool) -> np.ndarray:
    flags = np.zeros(steps, dtype=bool)
    flags[-1] = value
    return flags


def _check_exportable(game: str, episode: DemoEpisode, col: dict[str, np.ndarray]) -> None:
    """The rows the format leaves out must be what loading gives back, else the round
    trip would not be exact: the last row plays nothing and only the one before ends."""
    last = episode.states - 1
    done = np.zeros(episode.states, dtype=bool)
    done[last - 1] = True
    checks = {
        "the last row's action is 0": col["action"][last] == 0,
        "the last row's reward is 0": col["reward"][last, 0] == 0,
        "the last row is not terminated": not col["terminated"][last, 0],
        "only the row before the last is done": np.array_equal(col["done"][:, 0], done),
        "step counts the rows": np.array_equal(col["step"], np.arange(episode.states)),
    }
    failed = [what for what, ok in checks.items() if not ok]
    if failed:
        raise MinariDemoError(
            f"{game} demo id {episode.id}: cannot export it as a Minari episode, expected "
            f"{'; '.join(failed)}"
        )


# ---------------------------------------------------------------------------- load


def load_minari_demos(
    dataset_id: str,
    game: str,
    *,
    episodes: Iterable[int] | None = None,
    minari_root: str | os.PathLike | None = None,
) -> AtariHumanDemos:
    """The Minari dataset ``dataset_id`` as :class:`AtariHumanDemos` rows.

    Args:
        dataset_id: a local Minari dataset (nothing is downloaded).
        game: the game the frames must be of; its minimal action set must be the
            dataset's actions.
        episodes: ids to load: the ``demo.db`` ids of an export, else Minari's episode
            indices; all if None.
        minari_root: Minari's datasets root; default ``$MINARI_DATASETS_PATH`` or
            ``~/.minari/datasets``.

    Raises:
        MinariDemoError: no such dataset, frames that are not 84x84 grey, actions of
            another action set, another game, or ids the dataset does not hold.
    """
    minari = import_minari()
    game = resolve_game(game)
    with datasets_path(minari_root):
        try:
            dataset = minari.load_dataset(dataset_id)
        except FileNotFoundError:
            from minari.storage import get_dataset_path

            raise MinariDemoError(
                f"no Minari dataset {dataset_id} at {get_dataset_path(dataset_id)} "
                f"(${DATASETS_ENV}); make one with python -m torchrl_saev.demos export "
                f"--format minari --game {game} --dataset-id {dataset_id}"
            ) from None
    ours = dataset.storage.metadata.get(METADATA_KEY)
    _check_dataset(dataset, dataset_id, game, ours)
    listed = _listed_episodes(dataset, ours)
    chosen, skipped = _select(dataset_id, game, listed, ours, episodes)
    data, loaded = _read(dataset, chosen, dataset_id, game)
    return AtariHumanDemos.from_rows(game, data, loaded, skipped)


def _read(
    dataset, chosen: list[tuple[int, dict[str, Any]]], dataset_id: str, game: str
) -> tuple[TensorDict, list[DemoEpisode]]:
    """The rows of the ``chosen`` episodes, read one at a time, and their table."""
    columns, loaded = [], []
    episodes = dataset.iterate_episodes([index for index, _ in chosen])
    for (_, record), episode in zip(chosen, episodes, strict=True):
        rows = _episode_rows(episode, dataset_id, game)
        rows["episode"] = np.full(len(rows["step"]), record["id"], dtype=np.int64)
        columns.append(rows)
        facts = {"score": float(rows["reward"].sum()), **record}  # an export has its score
        start = sum(e.states for e in loaded)
        loaded.append(DemoEpisode(**facts, states=len(rows["step"]), start=start))
    return _tensordict(columns), loaded


def _check_dataset(dataset, dataset_id: str, game: str, ours: dict | None) -> None:
    import gymnasium as gym

    space = dataset.observation_space
    shape = tuple(getattr(space, "shape", None) or ())
    if shape not in GREY_SHAPES or getattr(space, "dtype", None) != np.uint8:
        raise MinariDemoError(
            f"Minari dataset {dataset_id} has observations {space}, of shape {shape}, but "
            f"the {game} env's frames are 84x84 grey uint8 {(DEMO_SIZE, DEMO_SIZE)} "
            f"(or {STORED_SHAPE}, see torchrl_saev.envs.frames)"
        )
    if ours is not None and ours.get("format") != FORMAT:
        raise MinariDemoError(
            f"Minari dataset {dataset_id} was exported in {METADATA_KEY} format "
            f"{ours.get('format')}; this version reads format {FORMAT}: export it again"
        )
    other = _dataset_game(dataset, ours)
    if other is not None and other != game:
        raise MinariDemoError(f"Minari dataset {dataset_id} holds {other}, not {game}")
    num_actions = len(minimal_action_set(game))
    actions = dataset.action_space
    if not isinstance(actions, gym.spaces.Discrete) or int(actions.n) != num_actions:
        raise MinariDemoError(
            f"Minari dataset {dataset_id} has actions {actions}, but {game}'s minimal action "
            f"set has {num_actions} (Discrete({num_actions}))"
        )


def _dataset_game(dataset, ours: dict | None) -> str | None:
    """The game the dataset says it is of, if it says so in a way we can read."""
    if ours is not None:
        return ours["game"]
    spec = dataset.spec.env_spec
    if spec is None:
        return None
    try:
        return resolve_game(spec.id)
    except UnknownGameError:  # not an ALE id; the action count is the only check
        return None


def _listed_episodes(dataset, ours: dict | None) -> list[dict[str, Any]]:
    """One :class:`DemoEpisode` record (without ``states`` and ``start``) per Minari
    episode, in order: the export's, else Minari's index as id (the score is the
    episode's return, summed when it is read)."""
    if ours is not None:
        records = [
            {k: v for k, v in r.items() if k not in ("states", "start")} for r in ours["episodes"]
        ]
        if len(records) != dataset.total_episodes:
            raise MinariDemoError(
                f"Minari dataset {dataset.spec.dataset_id} lists {len(records)} episodes in "
                f"its {METADATA_KEY} metadata but holds {dataset.total_episodes}"
            )
        return records
    return [
        {"id": int(i), "duration": "", "datetime": "", "host": ""}
        for i in range(dataset.total_episodes)
    ]


def _select(
    dataset_id: str,
    game: str,
    listed: list[dict[str, Any]],
    ours: dict | None,
    episodes: Iterable[int] | None,
) -> tuple[list[tuple[int, dict[str, Any]]], list[Skipped]]:
    """``(Minari index, record)`` of the ids asked for, and those the
    export had skipped (warned about, like the public files' incomplete episodes)."""
    by_id = {r["id"]: (i, r) for i, r in enumerate(listed)}
    if episodes is None:
        return list(by_id.values()), []
    wanted = sorted({int(e) for e in episodes})  # by id, like the public files' selection
    skipped_at_export = {s["id"]: Skipped(**s) for s in (ours or {}).get("skipped", [])}
    skipped = [skipped_at_export[i] for i in wanted if i not in by_id and i in skipped_at_export]
    missing = [i for i in wanted if i not in by_id and i not in skipped_at_export]
    if missing:
        raise MinariDemoError(
            f"Minari dataset {dataset_id} has no episode {missing} (it holds {sorted(by_id)}"
            f"{'' if ours else ', its Minari episode indices'}); set demos.episodes"
        )
    for s in skipped:
        warnings.warn(
            f"{game} demo id {s.id} ({s.datetime}) was skipped when {dataset_id} was "
            f"exported: {s.reason}; skipping it",
            stacklevel=4,
        )
    if not ours and len(wanted) < len(listed):
        warnings.warn(
            f"Minari dataset {dataset_id}: loading {len(wanted)} of its {len(listed)} "
            f"episodes (demos.episodes={wanted})",
            stacklevel=4,
        )
    chosen = [by_id[i] for i in wanted if i in by_id]
    if not chosen:
        raise MinariDemoError(f"Minari dataset {dataset_id}: none of episodes {wanted} loads")
    return chosen, skipped


def _episode_rows(episode, dataset_id: str, game: str) -> dict[str, np.ndarray]:
    """The rows of :class:`AtariHumanDemos` (without ``episode``) of one Minari episode."""
    steps = len(episode)
    frames = steps + 1
    where = f"Minari dataset {dataset_id} episode {episode.id}"
    if steps < 1:
        raise MinariDemoError(f"{where}: {steps} steps, an episode needs at least 1")
    pixels = np.asarray(episode.observations)
    if pixels.shape[0] != frames or pixels[0].size != DEMO_SIZE * DEMO_SIZE:
        raise MinariDemoError(
            f"{where}: observations of shape {pixels.shape}, expected {frames} frames "
            f"of {(DEMO_SIZE, DEMO_SIZE)}"
        )
    actions = _checked_actions(np.asarray(episode.actions), where, game)
    rewards = np.asarray(episode.rewards, dtype=np.float32)
    if not np.isfinite(rewards).all():
        raise MinariDemoError(f"{where}: a reward is not finite")
    infos = episode.infos or {}
    lives = _frame_info(infos, "lives", frames)
    terminal = _frame_info(infos, "terminal", frames)
    if terminal is None:  # not an export: the game's end, and life losses if lives are known
        terminal = np.concatenate([[False], np.asarray(episode.terminations, dtype=bool)])
        if lives is not None:
            terminal[1:] |= lives[1:] < lives[:-1]
    mask = _frame_info(infos, "mask", frames)
    if mask is None:  # every frame but the last was played from
        mask = np.arange(frames) < steps
    done = np.zeros(frames, dtype=bool)
    done[steps - 1] = True
    return {
        "pixels": pixels.reshape(frames, DEMO_SIZE, DEMO_SIZE),
        "action": np.concatenate([actions, [0]]).astype(np.int64),
        "reward": np.concatenate([rewards, [0]]).astype(np.float32)[:, None],
        "terminated": np.concatenate([terminal[1:], [False]]).astype(bool)[:, None],
        "done": done[:, None],
        "lives": (np.zeros(frames) if lives is None else lives).astype(np.int64),
        "step": np.arange(frames, dtype=np.int64),
        "mask": mask.astype(bool),
    }


def _checked_actions(actions: np.ndarray, where: str, game: str) -> np.ndarray:
    num_actions = len(minimal_action_set(game))
    if not np.issubdtype(actions.dtype, np.integer):
        raise MinariDemoError(f"{where}: actions must be integers, got {actions.dtype}")
    bad = np.flatnonzero((actions < 0) | (actions >= num_actions))
    if bad.size:
        raise MinariDemoError(
            f"{where}: action {actions[bad[0]]} at step {bad[0]} is outside {game}'s minimal "
            f"action set (0..{num_actions - 1})"
        )
    return actions


def _frame_info(infos: dict, key: str, frames: int) -> np.ndarray | None:
    """``infos[key]`` when it has one entry per frame (reset info plus step infos)."""
    value = infos.get(key)
    if value is None:
        return None
    value = np.asarray(value)
    return value if value.shape == (frames,) else None


def _tensordict(columns: Sequence[dict[str, np.ndarray]]) -> TensorDict:
    data = {key: torch.from_numpy(np.concatenate([c[key] for c in columns])) for key in columns[0]}
    return TensorDict(data, batch_size=[len(data["step"])])
