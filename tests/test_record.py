"""The human-demonstration recorder: keymap, 4-frame states, and a scripted round trip.

The round trip plays 300 frames of MsPacman headless (RIGHT for 100 frames,
then UP+RIGHT, then Q; Ms. Pac-Man eats dots on frames 268, 280 and 294),
writes them in the public layout and reads them back with the same code that
reads the downloaded demonstrations.
"""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import datetime as dt  # noqa: E402
import gzip  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import sqlite3  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import ale_py  # noqa: E402
import h5py  # noqa: E402
import numpy as np  # noqa: E402
import pygame  # noqa: E402
import pytest  # noqa: E402
from hydra import compose, initialize_config_dir  # noqa: E402

from torchrl_saev.data.unpickler import safe_load_pickle  # noqa: E402
from torchrl_saev.envs.frames import observe  # noqa: E402
from torchrl_saev.envs.games import gym_id, minimal_action_set  # noqa: E402
from torchrl_saev.record import record  # noqa: E402
from torchrl_saev.recording import (  # noqa: E402
    EpisodeMemory,
    Keymap,
    RecordingSession,
    ScriptedKeys,
)
from torchrl_saev.recording.writer import DEMO_TABLE_SQL  # noqa: E402

CONF = Path(__file__).resolve().parents[1] / "conf"
DEMO_ROOT = Path(os.environ.get("TORCHRL_SAEV_DEMO_ROOT", "/work/shared/atari_human_demo"))
REAL_PKL = next(iter(sorted((DEMO_ROOT / "MsPacmanNoFrameskip_v4").glob("data/*/*/*.pkl"))), None)
# P starts the (paused) episode; RIGHT for frames 0-99, UP+RIGHT for 100-299, Q at tick 300.
SCRIPT = [(0, "p", True), (0, "right", True), (100, "up", True), (300, "q", True)]
FRAMES = 300
DOTS = {268 // 4: 10.0, 280 // 4: 10.0, 294 // 4: 10.0}  # state index -> points (no sticky actions)
RIGHT, UPRIGHT = 2, 5  # MsPacman's minimal action set: NOOP UP RIGHT LEFT DOWN UPRIGHT ...


def _config(root, **overrides):
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        items = {"root": str(root), "host": "testhost", "realtime": "false", **overrides}
        return compose("record", overrides=[f"{k}={v}" for k, v in items.items()])


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Two scripted episodes recorded into one root (the second must get id 2)."""
    root = tmp_path_factory.mktemp("recordings")
    first = record(_config(root), keys=ScriptedKeys(SCRIPT))
    second = record(_config(root, seed=1), keys=ScriptedKeys(SCRIPT))
    return root, first + second


def test_config_defaults_match_the_original_collection():
    cfg = _config("/tmp/unused")
    assert (cfg.fps, cfg.time_limit_minutes, cfg.game, cfg.episodes) == (60, 20, "MsPacman", 1)


def test_keymap_combines_arrows_and_fire():
    pacman, pong = Keymap("MsPacman"), Keymap("Pong")
    assert pacman.meaning({pygame.K_UP, pygame.K_RIGHT}) == "UPRIGHT"
    assert pacman.action({pygame.K_UP, pygame.K_RIGHT}) == UPRIGHT
    assert pacman.meaning({pygame.K_DOWN, pygame.K_LEFT}) == "DOWNLEFT"
    assert pong.meaning({pygame.K_SPACE, pygame.K_LEFT}) == "LEFTFIRE"
    assert pong.action({pygame.K_SPACE, pygame.K_LEFT}) == 5
    assert pong.action({pygame.K_RIGHT}) == 2


def test_keymap_unmapped_opposite_and_missing_combinations():
    pacman, pong = Keymap("MsPacman"), Keymap("Pong")
    assert pacman.meaning({pygame.K_a, pygame.K_RETURN}) == "NOOP"
    assert pacman.meaning(set()) == "NOOP"
    assert pacman.meaning({pygame.K_UP, pygame.K_DOWN}) == "NOOP"  # opposite directions cancel
    assert pacman.meaning({pygame.K_SPACE}) == "NOOP"  # MsPacman has no FIRE
    assert pacman.meaning({pygame.K_SPACE, pygame.K_LEFT}) == "LEFT"
    assert pong.meaning({pygame.K_UP, pygame.K_SPACE}) == "FIRE"  # Pong has no UP
    assert pong.meaning({pygame.K_LEFT, pygame.K_RIGHT, pygame.K_SPACE}) == "FIRE"


def _frame(value):
    frame = np.zeros((210, 160, 3), np.uint8)
    frame[value * 10 : value * 10 + 10, :, value % 3] = 200 + value
    return frame


def test_memory_keeps_one_state_per_four_frames_and_the_partial_last_window():
    memory = EpisodeMemory(lives=3)
    rewards = [0, 10, 0, 50, 10, 0, 0, 200, 10, 10]
    lives = [3, 3, 3, 3, 3, 2, 2, 2, 2, 2]  # a life lost on frame 5, in the second window
    for t in range(10):
        state = lambda t=t: bytes([t]) * (t + 1)  # noqa: E731
        memory.add_frame(_frame(t), action=t, reward=rewards[t], lives=lives[t], state=state)
    memory.finish(lambda: bytes([99]) * 10)
    assert memory.actions == [0, 4, 8]
    assert memory.rewards == [60.0, 210.0, 20.0]
    assert memory.terminal == [False, True, True]
    assert memory.lives == [3, 2, 2]
    np.testing.assert_array_equal(memory.images[0], observe(_frame(2), _frame(3)))
    np.testing.assert_array_equal(memory.images[2], observe(_frame(8), _frame(9)))
    now = dt.datetime(2024, 1, 2, 3, 4, 5)
    episode = memory.episode(num_actions=9, start_time=now, end_time=now, quit=True)
    assert episode.full_state.shape == (3, 10)  # zero-padded to the longest state
    np.testing.assert_array_equal(episode.full_state[0], [3, 3, 3, 3, 0, 0, 0, 0, 0, 0])
    assert (episode.size, episode.total_reward, episode.total_steps) == (3, 290.0, 10)


def test_time_limit_ends_the_episode_without_a_quit():
    keys = ScriptedKeys([(0, "p", True), (0, "left", True)])
    with RecordingSession("MsPacman", time_limit_minutes=0.01, realtime=False, keys=keys) as s:
        episode = s.play_episode(seed=0)
    assert (episode.total_steps, episode.size, episode.quit, s.quit) == (36, 9, False, False)
    assert episode.actions.tolist() == [3] * 9
    assert episode.terminal.tolist() == [0] * 8 + [1]


def test_a_session_of_two_episodes_shares_one_log(tmp_path):
    # each episode starts paused; 0.01 minutes at 60 fps is 36 frames, so episode 2 waits at tick 36
    keys = ScriptedKeys([(0, "p", True), (0, "left", True), (36, "p", True)])
    written = record(_config(tmp_path, episodes=2, time_limit_minutes=0.01), keys=keys)
    assert [(w.id, w.size) for w in written] == [(1, 9), (2, 9)]
    assert safe_load_pickle(written[0].pkl)["actions"].tolist() == [3] * 9  # LEFT
    assert safe_load_pickle(written[1].pkl)["actions"].tolist() == [0] * 9  # keys reset: NOOP
    with sqlite3.connect(tmp_path / "MsPacmanNoFrameskip_v4" / "demo.db") as con:
        logs = con.execute("SELECT log_file, total_steps FROM demo_samples").fetchall()
    assert logs[0] == logs[1] and logs[0][1] == 36


def test_quit_before_playing_writes_nothing(tmp_path):
    assert record(_config(tmp_path), keys=ScriptedKeys([(0, "escape", True)])) == []
    assert not (tmp_path / "MsPacmanNoFrameskip_v4" / "demo.db").exists()


def test_recording_writes_the_scripted_states(recorded):
    _, written = recorded
    assert [w.id for w in written] == [1, 2]
    assert written[0].datetime_collected != written[1].datetime_collected
    memory = safe_load_pickle(written[0].pkl)
    assert memory["size"] == FRAMES // 4 == 75
    assert memory["actions"].tolist() == [RIGHT] * 25 + [UPRIGHT] * 50
    assert memory["terminal"].tolist() == [0] * 74 + [1]  # the quit marks the last state
    assert memory["lives"].tolist() == [3] * 75
    assert {i: r for i, r in enumerate(memory["rewards"].tolist()) if r} == DOTS
    assert written[0].total_reward == 30.0
    with gzip.open(written[0].images) as gz, h5py.File(io.BytesIO(gz.read())) as h5:
        images = h5["images"][:]
    assert images.shape == (75, 84, 84) and images.dtype == np.uint8


@pytest.mark.skipif(REAL_PKL is None, reason="public demonstrations not found")
def test_files_have_the_public_layout(recorded):
    root, written = recorded
    ours, theirs = safe_load_pickle(written[0].pkl), safe_load_pickle(REAL_PKL)
    assert list(ours) == list(theirs)
    for key, value in theirs.items():
        assert type(ours[key]) is type(value), key
        if isinstance(value, np.ndarray):
            assert ours[key].dtype == value.dtype and ours[key].ndim == value.ndim, key
    scalars = ("width", "height", "phi_length", "num_actions", "full_state_size")
    assert [ours[k] for k in scalars] == [84, 84, 4, 9, 7725]
    relative = written[0].pkl.relative_to(root)
    assert relative.parts[:3] == ("MsPacmanNoFrameskip_v4", "data", "testhost")
    assert relative.name == REAL_PKL.name and written[0].images.name == (
        REAL_PKL.name.replace(".pkl", "-images.h5.gz")
    )
    with gzip.open(written[0].images) as gz, h5py.File(io.BytesIO(gz.read())) as h5:
        real_images = REAL_PKL.with_name(written[0].images.name)
        with gzip.open(real_images) as rgz, h5py.File(io.BytesIO(rgz.read())) as real:
            assert dict(h5.attrs) == dict(real.attrs)
            assert dict(h5["images"].attrs).keys() == dict(real["images"].attrs).keys()


def test_demo_db_has_the_public_schema_and_rows(recorded):
    root, written = recorded
    game_dir = root / "MsPacmanNoFrameskip_v4"
    with sqlite3.connect(game_dir / "demo.db") as con:
        query = "SELECT sql FROM sqlite_master WHERE name='demo_samples'"
        (schema,) = con.execute(query).fetchone()
        con.row_factory = sqlite3.Row
        rows = [dict(r) for r in con.execute("SELECT * FROM demo_samples ORDER BY id")]
    assert schema == DEMO_TABLE_SQL
    real_db = DEMO_ROOT / "MsPacmanNoFrameskip_v4" / "demo.db"
    if real_db.exists():
        with sqlite3.connect(f"file:{real_db}?mode=ro", uri=True) as con:
            assert schema == con.execute("SELECT sql FROM sqlite_master").fetchone()[0]
    row = rows[0]
    assert row["datetime_collected"] == written[0].datetime_collected
    assert (row["env_id"], row["episodic_life"], row["frameskip"]) == (gym_id("MsPacman"), 1, 4)
    assert (row["memory_size"], row["total_steps"], row["time_limit"]) == (75, 300, "00:20:00")
    assert (row["hostname"], row["demo_speed_hz"]) == ("testhost", 60.0)
    assert row["total_reward"] == 30.0
    assert (game_dir / "log" / "testhost" / row["log_file"]).is_file()
    assert "id 1" in (game_dir / "log" / "testhost" / row["log_file"]).read_text()


def test_full_state_restores_the_emulator(recorded):
    """Restoring state 40 and playing window 41's four UPRIGHT frames reproduces image 41."""
    _, written = recorded
    memory = safe_load_pickle(written[0].pkl)
    with gzip.open(written[0].images) as gz, h5py.File(io.BytesIO(gz.read())) as h5:
        images = h5["images"][:]
    ale = ale_py.ALEInterface()
    ale.setFloat("repeat_action_probability", 0.0)
    ale.loadROM(ale_py.roms.get_rom_path("ms_pacman"))
    width = memory["full_state_size"]
    ale.restoreState(ale_py.ALEState(memory["full_state"][40][:width].tobytes()))
    frames = []
    for _ in range(4):
        ale.act(minimal_action_set("MsPacman")[UPRIGHT])
        frames.append(ale.getScreenRGB())
    np.testing.assert_array_equal(observe(frames[2], frames[3]), images[41])


def test_demos_loader_reads_the_recording(recorded, tmp_path):
    """The loader pairs image i with the action stored at i + 1 (the one played from it)."""
    from torchrl_saev.data import AtariHumanDemos

    root, written = recorded
    demos = AtariHumanDemos("MsPacman", root=root, cache_dir=tmp_path, strict=True, verify=False)
    assert demos.episode_ids == (1, 2) and len(demos) == 150
    assert [(e.states, e.score) for e in demos.episodes] == [(75, 30.0), (75, 30.0)]
    td = demos.data[:75]
    with gzip.open(written[0].images) as gz, h5py.File(io.BytesIO(gz.read())) as h5:
        np.testing.assert_array_equal(td["pixels"].numpy(), h5["images"][:])
    assert td["action"].tolist() == [RIGHT] * 24 + [UPRIGHT] * 50 + [0]
    assert td["mask"].tolist() == [True] * 74 + [False]  # the quit's terminal state is last
    assert td["step"].tolist() == list(range(75)) and td["episode"].tolist() == [1] * 75
    assert td["reward"][:, 0].tolist() == [DOTS.get(i + 1, 0.0) for i in range(75)]


def test_demos_stats_counts_the_recording(recorded, tmp_path):
    root, _ = recorded
    command = [
        sys.executable,
        "-m",
        "torchrl_saev.demos",
        "stats",
        "--root",
        str(root),
        "--no-verify",
    ]
    # no --episodes: the paper's ids are not all there, so every recorded id is listed
    command += ["--json", "--cache-dir", str(tmp_path)]
    out = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    (row,) = json.loads(out.stdout)["games"]
    assert (row["game"], row["states"], row["episodes"], row["episode_ids"]) == (
        "MsPacman",
        150,
        2,
        [1, 2],
    )
    assert (row["worst_score"], row["best_score"], row["skipped"]) == (30.0, 30.0, [])
