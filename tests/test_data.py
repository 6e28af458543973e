"""AtariHumanDemos on the public demonstrations and on small broken copies of them."""

from __future__ import annotations

import gzip
import io
import json
import os
import pickle
import re
import shutil
import sqlite3
import warnings

import h5py
import numpy as np
import pytest
import torch
from tensordict import MemoryMappedTensor

from torchrl_saev.data import (
    PAPER_EPISODES,
    AtariHumanDemos,
    DemoDataError,
    UnsafePickleError,
    read_demo_db,
    safe_load_pickle,
)
from torchrl_saev.demos import ALL, parse_episodes
from torchrl_saev.demos import main as demos_main
from torchrl_saev.envs.frames import resize_to_input
from torchrl_saev.envs.games import minimal_action_set
from torchrl_saev.functional import paper_value_transform
from torchrl_saev.return_space import ReturnSpace

torch.set_num_threads(1)

MSPACMAN_DIR = "MsPacmanNoFrameskip_v4"
PONG_DIR = "PongNoFrameskip_v4"
# MsPacman id 1: life losses (terminal in the file) at rows 97, 698 and 1233 (game over)
EP1_PKL = f"{MSPACMAN_DIR}/data/brownyoda/20181103_154354/MsPacmanNoFrameskip-v4.pkl"
# the smallest two MsPacman episodes, copied to make broken variants
SMALL = {4: "20181103_154850", 5: "20181103_155012"}


def load_pong(demo_root, cache, **kwargs) -> AtariHumanDemos:
    return AtariHumanDemos(
        "Pong", root=demo_root, episodes=PAPER_EPISODES["Pong"], cache_dir=cache, **kwargs
    )


# --- the public data -----------------------------------------------------------------------


def test_mspacman_matches_table1(mspacman_demos):
    demos = mspacman_demos
    assert len(demos) == 14_504
    assert demos.episode_ids == (1, 2, 3, 4, 5, 6, 7, 8)
    assert demos.skipped == []
    scores = [e.score for e in demos.episodes]
    assert (min(scores), max(scores)) == (4020.0, 18241.0)
    assert [e.states for e in demos.episodes] == [1234, 1443, 1659, 1130, 1057, 3161, 3518, 1302]
    assert [e.start for e in demos.episodes][:3] == [0, 1234, 2677]
    assert demos.episodes[0].host == "brownyoda"
    assert demos.episodes[0].datetime == "20181103_154354"
    assert demos.episodes[0].duration == "0:01:21.252518"


def test_rows_keys_shapes_dtypes(mspacman_demos):
    data = mspacman_demos.data
    n = 14_504
    expected = {
        "pixels": ((n, 84, 84), torch.uint8),
        "action": ((n,), torch.int64),
        "reward": ((n, 1), torch.float32),
        "terminated": ((n, 1), torch.bool),
        "done": ((n, 1), torch.bool),
        "lives": ((n,), torch.int64),
        "episode": ((n,), torch.int64),
        "step": ((n,), torch.int64),
        "mask": ((n,), torch.bool),
    }
    assert set(data.keys()) == set(expected)
    for key, (shape, dtype) in expected.items():
        assert data[key].shape == shape, key
        assert data[key].dtype == dtype, key
        assert isinstance(data[key], MemoryMappedTensor), key
    assert data["episode"][1233] == 1 and data["episode"][1234] == 2
    assert data["step"][1233] == 1233 and data["step"][1234] == 0


def test_rewards_sum_to_each_score(mspacman_demos):
    for e in mspacman_demos.episodes:
        rewards = mspacman_demos.data["reward"][e.start : e.start + e.states]
        assert rewards.sum().item() == e.score


def test_rows_are_aligned_to_torchrl(mspacman_demos, demo_root):
    """Row i: frame i, the action taken in it (file row i+1) and that action's outcome."""
    raw = safe_load_pickle(demo_root / EP1_PKL)
    ep = mspacman_demos.data[:1234]
    np.testing.assert_array_equal(ep["action"][:-1].numpy(), raw["actions"][1:])
    np.testing.assert_array_equal(ep["reward"][:-1, 0].numpy(), raw["rewards"][1:])
    np.testing.assert_array_equal(ep["lives"].numpy(), raw["lives"])
    assert torch.nonzero(ep["terminated"][:, 0]).flatten().tolist() == [96, 697, 1232]
    assert torch.nonzero(ep["done"][:, 0]).flatten().tolist() == [1232]
    # not decisions: reset fill copies 0-2, 98-100, 699-701 and the frames after a life loss
    not_decision = {0, 1, 2, 97, 98, 99, 100, 698, 699, 700, 701, 1233}
    assert set(torch.nonzero(~ep["mask"]).flatten().tolist()) == not_decision
    assert int((~mspacman_demos.data["mask"]).sum()) == 26 * 4  # 26 life segments in 8 games
    # the reset fill really is four copies of the segment's first frame
    for start in (0, 98, 699):
        for k in range(1, 4):
            assert torch.equal(ep["pixels"][start + k], ep["pixels"][start])
    # the first step moves the game (at 699 the screen stays still a step longer: the mask
    # rests on the emulator state, not the frame)
    assert not torch.equal(ep["pixels"][4], ep["pixels"][0])
    assert not torch.equal(ep["pixels"][102], ep["pixels"][98])
    assert torch.equal(ep["pixels"][703], ep["pixels"][699]) and ep["mask"][702]


def test_pong_skips_id1_with_warning(demo_root, demo_cache):
    with pytest.warns(
        UserWarning, match=r"Pong demo id 1 \(20181103_132257\).*\.pkl: file missing"
    ):
        pong = load_pong(demo_root, demo_cache)
    assert pong.episode_ids == (2, 3, 4, 5, 6)
    assert len(pong) == 16_277
    assert [i for i, _ in pong.skipped] == [1]
    assert "20181103_132257/PongNoFrameskip-v4.pkl: file missing" in pong.skipped[0][1]
    # re-opened from the cache, the skip is reported again
    with pytest.warns(UserWarning, match=r"id 1 \(20181103_132257\)"):
        assert len(load_pong(demo_root, demo_cache)) == 16_277


def test_pong_strict_raises(demo_root, demo_cache, tmp_path):
    for cache in (demo_cache, tmp_path):  # from a cache holding the skip, and decoding afresh
        with pytest.raises(DemoDataError, match=r"id 1 \(20181103_132257\).*\.pkl: file missing"):
            load_pong(demo_root, cache, strict=True)
    assert not any(tmp_path.rglob("*.memmap")), "a failed strict load must not leave a cache"


@pytest.mark.parametrize("game", ["MsPacman", "Pong"])
def test_actions_index_the_minimal_action_set(game, demo_root, demo_cache):
    game_dir = demo_root / f"{game}NoFrameskip_v4"
    minimal = minimal_action_set(game)
    values = set()
    for record in read_demo_db(game_dir / "demo.db", game):
        pkl = game_dir / record.relative_files()[0]
        if pkl.is_file():
            memory = safe_load_pickle(pkl)
            assert memory["num_actions"] == len(minimal)
            values |= set(np.unique(memory["actions"]).tolist())
    # every index of the minimal set is used, nothing beyond it
    assert values == set(range(len(minimal)))
    if game == "Pong":
        # Pong's minimal set is ALE ids (0, 1, 3, 4, 11, 12): stored 2 and 5 are not ALE ids of
        # it, so the files hold indices into the set, not ALE ids
        assert minimal == (0, 1, 3, 4, 11, 12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        demos = AtariHumanDemos(game, root=demo_root, cache_dir=demo_cache)
    actions = demos.data["action"][demos.data["mask"]]
    assert int(actions.min()) == 0 and int(actions.max()) == len(minimal) - 1


def test_frame_stacks_are_the_stored_frames(mspacman_demos):
    demos = mspacman_demos
    pixels = demos.data["pixels"]
    rows = [3, 50, 96, 101, 500, 1232, 1234 + 40]
    stacks84 = demos.frame_stacks(rows, input_size=84)
    for stack, i in zip(stacks84, rows, strict=True):
        for k in range(4):
            assert torch.equal(stack[k], pixels[i - 3 + k]), (i, k)
    stacks88 = demos.frame_stacks(rows)
    assert stacks88.shape == (7, 4, 88, 88) and stacks88.dtype == torch.uint8
    for stack, i in zip(stacks88, rows, strict=True):
        assert np.array_equal(stack[-1].numpy(), resize_to_input(pixels[i].numpy(), 88))


def test_frame_stacks_never_cross_a_terminal(mspacman_demos):
    demos = mspacman_demos
    pixels = demos.data["pixels"]
    # row 97 follows the life loss of row 96: a new segment starts there
    stack = demos.frame_stacks([97, 98, 99, 101], input_size=84)
    assert [torch.equal(stack[0, k], pixels[97]) for k in range(4)] == [True] * 4
    expected_rows = {98: [97, 97, 97, 98], 99: [97, 97, 98, 99], 101: [98, 99, 100, 101]}
    for s, (i, sources) in enumerate(expected_rows.items(), start=1):
        for k, j in enumerate(sources):
            assert torch.equal(stack[s, k], pixels[j]), (i, k)
    # the episode boundary (row 1234 = id 2's first row) is a segment start too
    first = demos.frame_stacks([1234, 1235], input_size=84)
    assert all(torch.equal(first[0, k], pixels[1234]) for k in range(4))
    assert torch.equal(first[1, 2], pixels[1234]) and torch.equal(first[1, 3], pixels[1235])
    # against a brute-force walk back over every row of two episodes
    terminated = demos.data["terminated"][:, 0].numpy()
    step = demos.data["step"].numpy()
    starts = demos.segment_start(torch.arange(2677)).tolist()
    for i in range(2677):
        j = i
        while step[j] != 0 and not terminated[j - 1]:
            j -= 1
        assert starts[i] == j, i


def test_returns(mspacman_demos):
    demos = mspacman_demos
    undiscounted = demos.returns(ReturnSpace(gamma=1.0, transformed=False))
    assert undiscounted.shape == (14_504, 1) and undiscounted.dtype == torch.float32
    # the first decision of each life gets the life's points; the three lives of id 1 sum to 5640
    firsts = [3, 101, 702]
    assert sum(undiscounted[i, 0].item() for i in firsts) == 5640.0
    assert torch.all(undiscounted[~demos.data["mask"]] == 0)
    g = demos.returns(ReturnSpace(gamma=0.99, transformed=False))
    reward = demos.data["reward"][:, 0]
    # last step of id 1's first life, then one backward step, by hand
    assert g[96, 0] == reward[96]
    assert torch.allclose(g[95, 0], reward[95] + 0.99 * g[96, 0])
    expected = torch.zeros(94)
    running = 0.0
    for t in range(96, 2, -1):
        running = reward[t].item() + 0.99 * running
        expected[t - 3] = running
    assert torch.allclose(g[3:97, 0], expected, rtol=1e-5)
    h = paper_value_transform()
    gh = demos.returns(ReturnSpace(gamma=0.99, transformed=True))
    assert torch.allclose(gh[96, 0], h(reward[96]))
    assert torch.allclose(gh[50, 0], h(reward[50] + 0.99 * h.inverse(gh[51, 0])))


def test_reopening_uses_the_cache_and_tracks_changes(demo_root, tmp_path):
    root = small_copy(demo_root, tmp_path)
    cache = tmp_path / "cache"
    first = AtariHumanDemos("MsPacman", root=root, cache_dir=cache, verify=False)
    again = AtariHumanDemos("MsPacman", root=root, cache_dir=cache, verify=False)
    assert len(again) == len(first) == 1130 + 1057
    assert torch.equal(again.data["pixels"][-1], first.data["pixels"][-1])
    assert len(list((cache / "MsPacman").iterdir())) == 1
    episode_folder(root, 5).joinpath("MsPacmanNoFrameskip-v4.pkl").unlink()
    with pytest.warns(UserWarning, match=r"id 5 \(20181103_155012\)"):
        changed = AtariHumanDemos("MsPacman", root=root, cache_dir=cache, verify=False)
    assert changed.episode_ids == (4,) and len(changed) == 1130


# --- a damaged cache ------------------------------------------------------------------------


def _cut_pixels(folder):
    path = folder / "pixels.memmap"
    os.truncate(path, path.stat().st_size // 2)


def _overwrite_pixels(folder):
    path = folder / "pixels.memmap"
    with path.open("r+b") as f:
        f.seek(path.stat().st_size // 4)
        f.write(bytes(path.stat().st_size // 4))


DAMAGED_CACHE = {
    "pixels cut to half": (_cut_pixels, r"pixels\.memmap has \d+ bytes, its manifest says"),
    "pixels overwritten": (_overwrite_pixels, r"pixels\.memmap does not match its manifest"),
    "garbage demos.json": (
        lambda f: (f / "demos.json").write_text("{not json"),
        r"demos\.json is unreadable \(JSONDecodeError",
    ),
    "foreign demos.json": (
        lambda f: (f / "demos.json").write_text("[1, 2]"),
        r"demos\.json is unreadable \(TypeError",
    ),
    "demos.json without manifest": (
        lambda f: (f / "demos.json").write_text('{"episodes": [], "skipped": []}'),
        r"demos\.json has no entry 'manifest'",
    ),
    "no demos.json": (lambda f: (f / "demos.json").unlink(), r"demos\.json is missing"),
    "no action.memmap": (lambda f: (f / "action.memmap").unlink(), r"action\.memmap is missing"),
    "garbage meta.json": (
        lambda f: (f / "meta.json").write_text("{}"),
        r"cannot load the memory map \(KeyError",
    ),
}


@pytest.mark.parametrize("case", list(DAMAGED_CACHE))
def test_a_damaged_cache_is_rebuilt(case, demo_root, tmp_path):
    damage, message = DAMAGED_CACHE[case]
    root = small_copy(demo_root, tmp_path)
    cache = tmp_path / "cache"
    first = AtariHumanDemos("MsPacman", root=root, cache_dir=cache, verify=False)
    pixels = first.data["pixels"].clone()
    action = first.data["action"].clone()
    (folder,) = (cache / "MsPacman").iterdir()
    del first
    damage(folder)
    with pytest.warns(UserWarning, match=rf"demonstration cache damaged: {folder}.*{message}"):
        again = AtariHumanDemos("MsPacman", root=root, cache_dir=cache, verify=False)
    assert torch.equal(again.data["pixels"], pixels) and torch.equal(again.data["action"], action)
    assert again.episode_ids == (4, 5)
    # the damaged folder was replaced in place, nothing is left beside it
    assert list((cache / "MsPacman").iterdir()) == [folder]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        AtariHumanDemos("MsPacman", root=root, cache_dir=cache, verify=False)


# --- broken copies ---------------------------------------------------------------------------


def small_copy(demo_root, tmp_path):
    """``tmp_path/root`` with MsPacman's demo.db and the data of ids 4 and 5."""
    root = tmp_path / "root"
    game_dir = root / MSPACMAN_DIR
    game_dir.mkdir(parents=True)
    # demo.db lists all 8 ids; keep only the two copied
    shutil.copy(demo_root / MSPACMAN_DIR / "demo.db", game_dir / "demo.db")
    con = sqlite3.connect(game_dir / "demo.db")
    con.execute("DELETE FROM demo_samples WHERE id NOT IN (4, 5)")
    con.commit()
    con.close()
    for stamp in SMALL.values():
        src = demo_root / MSPACMAN_DIR / "data" / "brownyoda" / stamp
        shutil.copytree(src, game_dir / "data" / "brownyoda" / stamp)
    return root


def episode_folder(root, demo_id):
    return root / MSPACMAN_DIR / "data" / "brownyoda" / SMALL[demo_id]


def write_h5_gz(path, **datasets):
    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as h5:
        for name, array in datasets.items():
            h5.create_dataset(name, data=array)
    path.write_bytes(gzip.compress(buffer.getvalue()))


def rewrite_pkl(path, **changes):
    memory = safe_load_pickle(path)
    memory.update(changes)
    path.write_bytes(pickle.dumps(memory, protocol=4))


def _missing_pkl(folder):
    (folder / "MsPacmanNoFrameskip-v4.pkl").unlink()


def _missing_images(folder):
    (folder / "MsPacmanNoFrameskip-v4-images.h5.gz").unlink()


def _truncated_gzip(folder):
    path = folder / "MsPacmanNoFrameskip-v4-images.h5.gz"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _no_images_dataset(folder):
    write_h5_gz(folder / "MsPacmanNoFrameskip-v4-images.h5.gz", frames=np.zeros((3, 84, 84), "u1"))


def _short_images(folder):
    path = folder / "MsPacmanNoFrameskip-v4-images.h5.gz"
    with h5py.File(io.BytesIO(gzip.decompress(path.read_bytes())), "r") as h5:
        images = h5["images"][()]
    write_h5_gz(path, images=images[:-1])


def _wrong_frame_shape(folder):
    write_h5_gz(
        folder / "MsPacmanNoFrameskip-v4-images.h5.gz", images=np.zeros((1057, 80, 84), "u1")
    )


def _action_out_of_set(folder):
    path = folder / "MsPacmanNoFrameskip-v4.pkl"
    actions = safe_load_pickle(path)["actions"].copy()
    actions[10] = 9
    rewrite_pkl(path, actions=actions)


def _change_array(key, row, value, dtype=None):
    def damage(folder):
        path = folder / "MsPacmanNoFrameskip-v4.pkl"
        array = safe_load_pickle(path)[key].astype(dtype or safe_load_pickle(path)[key].dtype)
        array[row] = value
        rewrite_pkl(path, **{key: array})

    return damage


def _wrong_num_actions(folder):
    rewrite_pkl(folder / "MsPacmanNoFrameskip-v4.pkl", num_actions=18)


def _no_folder(folder):
    shutil.rmtree(folder)


BROKEN = {
    "missing pkl": (_missing_pkl, r"20181103_155012/MsPacmanNoFrameskip-v4\.pkl: file missing"),
    "missing images": (_missing_images, r"-images\.h5\.gz: file missing"),
    "truncated gzip": (_truncated_gzip, r"-images\.h5\.gz: truncated or corrupt gzip"),
    "no images dataset": (_no_images_dataset, r"-images\.h5\.gz: HDF5 has no dataset 'images'"),
    "frame shape": (_wrong_frame_shape, r"-images\.h5\.gz: 'images' is uint8 \(1057, 80, 84\)"),
    "lengths disagree": (_short_images, r"-images\.h5\.gz: 1056 images but .*\.pkl has 1057 rows"),
    "action outside set": (
        _action_out_of_set,
        r"\.pkl: action 9 at row 10 is outside MsPacman's minimal action set \(0\.\.8\)",
    ),
    "negative action": (
        _change_array("actions", 10, -1, np.int64),
        r"\.pkl: action -1 at row 10 is outside MsPacman's minimal action set",
    ),
    "float actions": (
        _change_array("actions", 10, 1.5, np.float32),
        r"\.pkl: 'actions' must be integers, got float32",
    ),
    "nan reward": (
        _change_array("rewards", 7, np.nan),
        r"\.pkl: reward nan at row 7 is not finite",
    ),
    "inf reward": (
        _change_array("rewards", 7, np.inf),
        r"\.pkl: reward inf at row 7 is not finite",
    ),
    "negative lives": (_change_array("lives", 3, -1), r"\.pkl: lives -1 at row 3 is negative"),
    "float lives": (
        _change_array("lives", 3, 2.5, np.float64),
        r"\.pkl: 'lives' must be integers, got float64",
    ),
    "num_actions": (_wrong_num_actions, r"\.pkl: num_actions is 18 but MsPacman's minimal"),
    "no data folder": (_no_folder, r"20181103_155012: data folder missing for demo\.db id 5"),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_bad_input(case, demo_root, tmp_path):
    damage, message = BROKEN[case]
    root = small_copy(demo_root, tmp_path)
    damage(episode_folder(root, 5))
    with pytest.raises(DemoDataError, match=message):
        AtariHumanDemos(
            "MsPacman", root=root, strict=True, cache_dir=tmp_path / "cache", verify=False
        )
    with pytest.warns(UserWarning, match=r"MsPacman demo id 5 \(20181103_155012\).*" + message):
        demos = AtariHumanDemos("MsPacman", root=root, cache_dir=tmp_path / "cache", verify=False)
    assert demos.episode_ids == (4,) and len(demos) == 1130
    assert demos.skipped[0][0] == 5
    assert re.search(message, demos.skipped[0][1])


def test_no_usable_episode_is_an_error(demo_root, tmp_path):
    root = small_copy(demo_root, tmp_path)
    for demo_id in SMALL:
        _missing_pkl(episode_folder(root, demo_id))
    with pytest.raises(DemoDataError, match=r"no usable MsPacman episodes \(id 4: .*id 5: "):
        AtariHumanDemos("MsPacman", root=root, cache_dir=tmp_path / "cache", verify=False)


def test_unknown_episode_id(demo_root, tmp_path):
    with pytest.raises(DemoDataError, match=r"demo\.db: no episode with id \[9\]"):
        AtariHumanDemos("MsPacman", root=demo_root, episodes=[1, 9], cache_dir=tmp_path)


# --- the restricted unpickler ---------------------------------------------------------------


class _RunsCommand:
    def __init__(self, command):
        self.command = command

    def __reduce__(self):
        return os.system, (self.command,)


class _Evals:
    def __reduce__(self):
        return eval, ("1 + 1",)


def test_malicious_pickle_runs_nothing(tmp_path):
    marker = tmp_path / "pwned"
    path = tmp_path / "evil.pkl"
    payload = {"actions": np.zeros(3, np.uint8), "x": _RunsCommand(f"touch {marker}")}
    path.write_bytes(pickle.dumps(payload, protocol=4))
    with pytest.raises(UnsafePickleError, match=rf"{path}: refusing .* global (posix|nt)\.system"):
        safe_load_pickle(path)
    assert not marker.exists()
    path.write_bytes(pickle.dumps(_Evals()))
    with pytest.raises(UnsafePickleError, match=r"global builtins\.eval"):
        safe_load_pickle(path)


def test_malicious_pickle_is_never_skipped(demo_root, tmp_path):
    root = small_copy(demo_root, tmp_path)
    marker = tmp_path / "pwned"
    pkl = episode_folder(root, 5) / "MsPacmanNoFrameskip-v4.pkl"
    pkl.write_bytes(pickle.dumps(_RunsCommand(f"touch {marker}")))
    with pytest.raises(UnsafePickleError, match="posix.system|nt.system"):
        AtariHumanDemos("MsPacman", root=root, cache_dir=tmp_path / "cache", verify=False)
    assert not marker.exists()


def test_safe_load_reads_plain_values_and_arrays(tmp_path):
    path = tmp_path / "ok.pkl"
    value = {"a": np.arange(4, dtype=np.int32), "s": np.float32(2.5), "t": (1, "x", None, {1, 2})}
    path.write_bytes(pickle.dumps(value, protocol=4))
    loaded = safe_load_pickle(path)
    np.testing.assert_array_equal(loaded["a"], value["a"])
    assert loaded["s"] == np.float32(2.5) and loaded["t"] == (1, "x", None, {1, 2})


# --- python -m torchrl_saev.demos stats ------------------------------------------------------


def test_parse_episodes():
    assert parse_episodes("1-6,8") == [1, 2, 3, 4, 5, 6, 8]
    assert parse_episodes("all") == ALL


def test_stats_json(demo_root, demo_cache, capsys):
    argv = ["stats", "--root", str(demo_root), "--cache-dir", str(demo_cache), "--json"]
    assert demos_main(argv) == 0
    games = {g["game"]: g for g in json.loads(capsys.readouterr().out)["games"]}
    assert set(games) == {"MsPacman", "Pong"}
    mspacman, pong = games["MsPacman"], games["Pong"]
    assert (mspacman["worst_score"], mspacman["best_score"]) == (4020.0, 18241.0)
    assert (mspacman["states"], mspacman["episodes"], mspacman["skipped"]) == (14_504, 8, [])
    assert (pong["worst_score"], pong["best_score"]) == (-13.0, 5.0)
    assert (pong["states"], pong["episodes"], pong["episode_ids"]) == (16_277, 5, [2, 3, 4, 5, 6])
    assert [(s["id"], s["datetime"]) for s in pong["skipped"]] == [(1, "20181103_132257")]


def test_stats_text(demo_root, demo_cache, capsys):
    argv = ["stats", "--root", str(demo_root), "--cache-dir", str(demo_cache)]
    assert demos_main(argv + ["--game", "MsPacman", "Pong"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split() == ["MsPacman", "4,020", "18,241", "14,504", "8"]
    assert lines[2].split() == ["Pong", "-13", "5", "16,277", "5"]
    assert lines[3].startswith("Pong: skipped id 1 (20181103_132257):")
    assert demos_main(argv + ["--game", "Pong", "--episodes", "2-8"]) == 0
    assert capsys.readouterr().out.splitlines()[1].split() == ["Pong", "-19", "5", "20,719", "7"]


def test_stats_error_exit(tmp_path, capsys):
    assert demos_main(["stats", "--root", str(tmp_path)]) == 2  # a library error: one line, 2
    assert "no <Game>NoFrameskip_v4/demo.db found" in capsys.readouterr().err
