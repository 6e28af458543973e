"""Minari in and out: ``demos export --format minari`` and ``demos.source=minari:<id>``.

Most tests use two synthetic Pong episodes of a dozen frames, laid out like the public
files' rows (a reset fill, a life loss, one game over and one stopped recording); the
``slow`` one exports the real Pong episode 2 and compares it with the pkl/h5 source.
Every test writes into its own ``$MINARI_DATASETS_PATH``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from types import SimpleNamespace

import minari
import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

from torchrl_saev import demos as demos_cli
from torchrl_saev.data import AtariHumanDemos, DemoDataError, DemoEpisode
from torchrl_saev.data.minari_demos import (
    EXTRA_HINT,
    MinariDemoError,
    export_minari,
    load_minari_demos,
)
from torchrl_saev.data.sources import canonical_source, load_demo_source, parse_source
from torchrl_saev.return_space import ReturnSpace

CONF = str(Path(__file__).resolve().parent.parent / "conf")
DATASET = "test_ns/pong/human-v0"
ID_BY_EPISODE = (3, 7)  # demo.db ids, not Minari's indices 0 and 1
SPACES = (ReturnSpace(transformed=False), ReturnSpace(gamma=0.99), ReturnSpace(clip_rewards=True))


@pytest.fixture
def minari_root(tmp_path, monkeypatch) -> Path:
    root = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return root


def fake_episode(rng, states: int, *, life_lost_at: int, game_over: bool) -> dict:
    """One episode's rows as :func:`torchrl_saev.data.episode.episode_rows` makes them."""
    terminated = np.zeros(states, dtype=bool)
    terminated[life_lost_at] = True
    terminated[states - 2] = game_over
    done = np.zeros(states, dtype=bool)
    done[states - 2] = True
    mask = np.ones(states, dtype=bool)
    mask[:2] = False  # the reset fill: the first frame stored three times
    mask[life_lost_at + 1] = False  # the frame after the life loss
    mask[-1] = False
    action = rng.integers(0, 6, states)
    reward = rng.choice(np.array([-1.0, 0.0, 1.0], dtype=np.float32), states)
    action[-1], reward[-1] = 0, 0.0
    return {
        "pixels": rng.integers(0, 256, (states, 84, 84), dtype=np.uint8),
        "action": action.astype(np.int64),
        "reward": reward[:, None],
        "terminated": terminated[:, None],
        "done": done[:, None],
        "lives": np.where(np.arange(states) > life_lost_at, 2, 3).astype(np.int64),
        "step": np.arange(states, dtype=np.int64),
        "mask": mask,
    }


@pytest.fixture
def synthetic() -> AtariHumanDemos:
    """Two Pong episodes: demo id 3 ends in a game over, id 7 when the recording stopped."""
    rng = np.random.default_rng(0)
    rows = [
        fake_episode(rng, 12, life_lost_at=5, game_over=True),
        fake_episode(rng, 10, life_lost_at=4, game_over=False),
    ]
    episodes, start = [], 0
    for demo_id, r in zip(ID_BY_EPISODE, rows, strict=True):
        r["episode"] = np.full(len(r["step"]), demo_id, dtype=np.int64)
        states = len(r["step"])
        score = float(r["reward"].sum())
        episodes.append(
            DemoEpisode(demo_id, score, states, "0:01:00", f"2018110{demo_id}", "h", start)
        )
        start += states
    data = {k: torch.from_numpy(np.concatenate([r[k] for r in rows])) for k in rows[0]}
    return AtariHumanDemos.from_rows("Pong", TensorDict(data, batch_size=[start]), episodes)


def assert_same_demos(loaded: AtariHumanDemos, expected: AtariHumanDemos) -> None:
    """Rows, episodes, every frame stack and the returns in several spaces, bit for bit."""
    assert set(loaded.data.keys()) == set(expected.data.keys())
    for key in expected.data.keys():
        got, want = loaded.data[key], expected.data[key]
        assert got.dtype == want.dtype and got.shape == want.shape, key
        assert torch.equal(got, want), key
    assert loaded.episodes == expected.episodes
    everything = np.arange(len(expected))
    assert torch.equal(loaded.frame_stacks(everything), expected.frame_stacks(everything))
    assert torch.equal(loaded.segment_start(everything), expected.segment_start(everything))
    for space in SPACES:
        assert torch.equal(loaded.returns(space), expected.returns(space)), space


def test_export_then_load_is_bit_for_bit(synthetic, minari_root):
    path = export_minari(synthetic, DATASET)
    assert path == minari_root / DATASET
    assert_same_demos(load_minari_demos(DATASET, "Pong"), synthetic)
    # through the demos.source factory, one episode by its demo.db id
    one = load_demo_source(f"minari:{DATASET}", "Pong", episodes=[7])
    assert one.episode_ids == (7,)
    assert torch.equal(one.data["pixels"], synthetic.data["pixels"][12:])
    assert torch.equal(one.returns(SPACES[1]), synthetic.returns(SPACES[1])[12:])


def test_minari_sees_the_episodes_and_the_source(synthetic, minari_root):
    export_minari(synthetic, DATASET)
    dataset = minari.load_dataset(DATASET)
    assert dataset.total_episodes == 2
    assert dataset.total_steps == len(synthetic) - 2  # an episode's last frame is no step
    assert dataset.spec.env_spec.id == "PongNoFrameskip-v4"
    assert dataset.observation_space.shape == (1, 84, 84)
    first, second = dataset.iterate_episodes()
    pixels = synthetic.data["pixels"].numpy()
    np.testing.assert_array_equal(first.observations[:, 0], pixels[:12])
    np.testing.assert_array_equal(first.actions, synthetic.data["action"][:11].numpy())
    assert first.terminations[-1] and not first.truncations[-1]  # game over
    assert second.truncations[-1] and not second.terminations[-1]  # recording stopped
    assert not first.terminations[:-1].any()  # a life loss is in infos, not an episode end
    assert first.infos["terminal"][6] and first.infos["lives"][6] == 2
    ours = dataset.storage.metadata["torchrl_saev"]
    assert [e["id"] for e in ours["episodes"]] == list(ID_BY_EPISODE)
    assert [e["datetime"] for e in ours["episodes"]] == ["20181103", "20181107"]
    assert ours["source"]["repository"] == "https://github.com/gabrieledcjr/atari_human_demo"
    assert len(ours["source"]["commit"]) == 40
    assert "RGB2GRAY" in ours["frame_pipeline"]


def torchrl_replay(tmp_path):
    """TorchRL's reader, offline: ``load_from_local_minari=True`` reads the HDF5 file under
    ``$MINARI_DATASETS_PATH`` instead of downloading it. (It needs two episodes or more:
    with one it fails on ``max(*episodes)``, in torchrl 0.15.)"""
    from torchrl.data.datasets import MinariExperienceReplay

    return MinariExperienceReplay(
        DATASET, batch_size=4, root=tmp_path / "torchrl", load_from_local_minari=True
    )


#: every row but each episode's final frame: TorchRL's rows, one per step
STEPS = np.r_[0:11, 12:21]


def test_torchrl_opens_the_export(synthetic, minari_root, tmp_path):
    export_minari(synthetic, DATASET)
    replay = torchrl_replay(tmp_path)
    rows = replay[:]
    assert len(replay) == len(STEPS)
    assert rows["observation"].shape == (len(STEPS), 1, 84, 84)
    assert rows["observation"].dtype == torch.uint8
    assert rows["next", "observation"].shape == (len(STEPS), 1, 84, 84)
    assert rows["action"].dtype == torch.int64
    assert rows["next", "reward"].shape == (len(STEPS), 1)
    assert set(rows["info"].keys()) == {"lives", "terminal", "mask"}
    assert replay.metadata["observation_space"].shape == (1, 84, 84)
    assert replay.metadata["action_space"].n == 6
    assert len(replay.sample()) == 4


@pytest.mark.xfail(
    reason="torchrl 0.15.0's MinariExperienceReplay fills its rows, then replaces them by "
    "td_data.memmap_like(...), which is contentless: every value it returns is 0",
    strict=False,
)
def test_torchrl_reads_the_exports_values(synthetic, minari_root, tmp_path):
    export_minari(synthetic, DATASET)
    rows = torchrl_replay(tmp_path)[:]
    pixels = synthetic.data["pixels"]
    assert torch.equal(rows["observation"][:, 0], pixels[STEPS])
    assert torch.equal(rows["next", "observation"][:, 0], pixels[STEPS + 1])
    assert torch.equal(rows["action"], synthetic.data["action"][STEPS])
    assert torch.equal(rows["next", "reward"], synthetic.data["reward"][STEPS])
    assert rows["next", "done"][:, 0].nonzero().flatten().tolist() == [10, 19]
    assert rows["episode"].tolist() == [0] * 11 + [1] * 9
    assert torch.equal(rows["info", "mask"], synthetic.data["mask"][STEPS])


def foreign_dataset(dataset_id: str, shape: tuple[int, ...], num_actions: int = 6, **env):
    """A dataset made elsewhere: two episodes of 4 steps, ``lives`` in its infos."""
    import gymnasium as gym
    from minari.data_collector import EpisodeBuffer

    rng = np.random.default_rng(1)
    buffers = [
        EpisodeBuffer(
            observations=rng.integers(0, 256, (5, *shape), dtype=np.uint8),
            actions=rng.integers(0, num_actions, 4),
            rewards=np.array([0.0, 1.0, -1.0, 0.5]),
            terminations=np.array([False, False, False, True]),
            truncations=np.zeros(4, dtype=bool),
            infos={"lives": np.array([3, 3, 2, 2, 1])},
        )
        for _ in range(2)
    ]
    with pytest.warns(UserWarning):  # Minari asks for an author and such
        minari.create_dataset_from_buffers(
            dataset_id,
            buffers,
            observation_space=gym.spaces.Box(0, 255, shape, np.uint8),
            action_space=gym.spaces.Discrete(num_actions),
            **env,
        )
    return buffers


def test_another_frame_pipeline_is_refused_naming_both_shapes(minari_root):
    foreign_dataset("elsewhere/pong/rgb-v0", (210, 160, 3))
    with pytest.raises(MinariDemoError) as err:
        load_demo_source("minari:elsewhere/pong/rgb-v0", "Pong")
    message = str(err.value)
    assert "elsewhere/pong/rgb-v0" in message
    assert "(210, 160, 3)" in message and "(84, 84)" in message


def test_another_action_set_or_game_is_refused(minari_root):
    foreign_dataset("elsewhere/breakout-v0", (84, 84), num_actions=4)
    with pytest.raises(MinariDemoError, match=r"Discrete\(4\).*Pong.*Discrete\(6\)"):
        load_minari_demos("elsewhere/breakout-v0", "Pong")
    foreign_dataset("elsewhere/other-v0", (84, 84), num_actions=9, env="MsPacmanNoFrameskip-v4")
    with pytest.raises(MinariDemoError, match="holds MsPacman, not Pong"):
        load_minari_demos("elsewhere/other-v0", "Pong")


def test_a_dataset_made_elsewhere_loads_as_demonstrations(minari_root):
    buffers = foreign_dataset("elsewhere/pong/grey-v0", (84, 84))
    demos = load_minari_demos("elsewhere/pong/grey-v0", "Pong")
    assert demos.episode_ids == (0, 1)  # Minari's indices
    assert len(demos) == 10
    decoded = next(minari.load_dataset("elsewhere/pong/grey-v0").iterate_episodes())
    # its frames are what Minari's JPEG kept, read as they are
    assert torch.equal(demos.data["pixels"][:5], torch.from_numpy(decoded.observations))
    assert torch.equal(demos.data["action"][:5], torch.tensor([*buffers[0].actions, 0]))
    assert demos.data["reward"][:5, 0].tolist() == [0.0, 1.0, -1.0, 0.5, 0.0]
    # a lost life ends a segment, like the game's end; every frame but the last is played
    assert demos.data["terminated"][:5, 0].tolist() == [False, True, False, True, False]
    assert demos.data["mask"][:5].tolist() == [True, True, True, True, False]
    assert demos.episodes[0].score == 0.5
    with pytest.warns(UserWarning, match="loading 1 of its 2 episodes"):
        assert load_minari_demos("elsewhere/pong/grey-v0", "Pong", episodes=[1]).episode_ids == (1,)
    with pytest.raises(MinariDemoError, match=r"no episode \[5\].*\[0, 1\]"):
        load_minari_demos("elsewhere/pong/grey-v0", "Pong", episodes=[5])


def test_a_missing_dataset_says_where_it_looked(minari_root):
    with pytest.raises(MinariDemoError, match=rf"no Minari dataset nope/x-v0 at {minari_root}"):
        load_demo_source("minari:nope/x-v0", "Pong")


def test_source_values():
    assert parse_source(None) is None and parse_source("") is None
    assert parse_source(" minari:a/b-v0 ") == "a/b-v0"
    assert canonical_source("minari: a/b-v0") == "minari:a/b-v0"
    for bad in ("pkl", "minari:", "hf:a/b"):
        with pytest.raises(DemoDataError, match="demos.source"):
            parse_source(bad)


def test_without_minari_both_ways_fail_naming_the_extra(monkeypatch, capsys, synthetic, tmp_path):
    from torchrl_saev.cli.errors import report_error
    from torchrl_saev.pretrain import pretrain_job
    from torchrl_saev.pretraining.data import build_data

    monkeypatch.setitem(sys.modules, "minari", None)  # import minari raises ImportError
    # demos.source=minari:... in pre-training (the SIL memory loads through the same call)
    job = pretrain_job(hydra_cfg(tmp_path, "demos.source=minari:atari_human_demo/pong/human-v0"))
    with pytest.raises(MinariDemoError) as err:
        build_data(job)
    assert report_error("pretrain", err.value) == 2
    assert_one_line(capsys, "pretrain")
    with pytest.raises(MinariDemoError, match=re.escape(EXTRA_HINT)):
        export_minari(synthetic)
    assert demos_cli.main(["export", "--format", "minari", "--game", "Pong"]) == 2
    assert_one_line(capsys, "demos")


def assert_one_line(capsys, command: str) -> None:
    """The command printed one error line, naming the extra to install."""
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"{command}: error: ") and EXTRA_HINT in line, line


def test_export_command(synthetic, minari_root, monkeypatch, capsys):
    # the command's own work on the synthetic rows; the slow test reads the real files
    monkeypatch.setattr(demos_cli, "AtariHumanDemos", lambda *args, **kwargs: synthetic)
    argv = ["export", "--format", "minari", "--game", "Pong", "--dataset-id", DATASET]
    assert demos_cli.main(argv) == 0
    out = capsys.readouterr().out
    assert f"2 episode(s), 20 steps written as Minari dataset {DATASET}" in out
    assert f"demos.source=minari:{DATASET}" in out
    assert demos_cli.main(argv) == 2  # it exists
    assert "--force" in capsys.readouterr().err
    elsewhere = minari_root.parent / "elsewhere"
    assert demos_cli.main([*argv, "--force", "--minari-root", str(elsewhere)]) == 0
    assert (elsewhere / DATASET / "data" / "main_data.hdf5").is_file()


def hydra_cfg(tmp_path, *overrides: str):
    base = ["game=Pong", f"run_dir={tmp_path}/run", "pretrain=sl_v_ae", "algo=a3ctb_sil"]
    with initialize_config_dir(config_dir=CONF, version_base=None):
        return compose(config_name="config", overrides=[*base, *overrides])


def test_the_cache_key_names_only_another_source(tmp_path):
    from torchrl_saev.pretrain import pretrain_job
    from torchrl_saev.pretraining.cache import cache_path

    default = pretrain_job(hydra_cfg(tmp_path))
    assert "source" not in default.key()
    minari_job = pretrain_job(hydra_cfg(tmp_path, f"demos.source=minari:{DATASET}"))
    assert minari_job.key()["source"] == f"minari:{DATASET}"
    assert cache_path(minari_job) != cache_path(default)


def test_pretraining_and_the_sil_memory_read_the_source(synthetic, minari_root, tmp_path):
    from torchrl_saev.pretrain import pretrain_job
    from torchrl_saev.pretraining.data import build_data
    from torchrl_saev.train import load_demonstrations

    export_minari(synthetic, DATASET)
    cfg = hydra_cfg(tmp_path, f"demos.source=minari:{DATASET}", "demos.episodes=[3,7]")
    job = pretrain_job(cfg)
    train = build_data(job).train
    decisions = synthetic.data["mask"].nonzero().flatten()
    assert torch.equal(train["pixels"], synthetic.frame_stacks(decisions))
    assert torch.equal(train["action"], synthetic.data["action"][decisions])
    assert torch.equal(train["return"], synthetic.returns(job.return_space)[decisions])

    added = []
    memory = SimpleNamespace(add_demonstrations=lambda rows, input_size: added.append(rows) or 1)
    space = job.return_space
    assert load_demonstrations(cfg, SimpleNamespace(memory=memory), space) == 1
    expected = synthetic.data.exclude("reward").set(
        "reward", space.reward(synthetic.data["reward"])
    )
    assert (added[0] == expected).all()


@pytest.mark.slow
def test_real_pong_round_trip(demo_root, demo_cache, minari_root, tmp_path, monkeypatch):
    """The real Pong episode 2: exported, then read through ``demos.source``, gives the
    states, actions and returns of the pkl/h5 files, bit for bit."""
    from torchrl_saev.pretrain import pretrain_job
    from torchrl_saev.pretraining.data import build_data, load_demos
    from torchrl_saev.train import load_demonstrations

    monkeypatch.setenv("TORCHRL_SAEV_DEMO_CACHE", str(demo_cache))  # pre-training's pkl loads
    argv = ["export", "--format", "minari", "--game", "Pong", "--root", str(demo_root)]
    argv += ["--episodes", "2", "--cache-dir", str(demo_cache)]
    assert demos_cli.main(argv) == 0
    common = [f"demos.root={demo_root}", "demos.download=false", "demos.episodes=[2]"]
    pkl_job = pretrain_job(hydra_cfg(tmp_path, *common))
    minari_job = pretrain_job(
        hydra_cfg(tmp_path, *common, "demos.source=minari:atari_human_demo/pong/human-v0")
    )
    pkl = AtariHumanDemos("Pong", root=demo_root, episodes=[2], cache_dir=demo_cache)
    assert len(pkl) == 2529
    assert_same_demos(load_demos(minari_job), pkl)
    # pre-training's states, actions and returns
    space = minari_job.return_space
    want = build_data(pkl_job).train
    got = build_data(minari_job).train
    for key in ("pixels", "action", "return"):
        assert torch.equal(got[key], want[key]), key
    # and the SIL memory's rows
    added = []
    memory = SimpleNamespace(add_demonstrations=lambda rows, input_size: added.append(rows) or 1)
    for job_cfg in (common, [*common, "demos.source=minari:atari_human_demo/pong/human-v0"]):
        load_demonstrations(hydra_cfg(tmp_path, *job_cfg), SimpleNamespace(memory=memory), space)
    assert (added[0] == added[1]).all()
