"""Videos of the testing games (``eval.video``), their logger copy, and ``play``."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

import torchrl_saev.pretraining.published as published
from torchrl_saev.artefacts import game_video
from torchrl_saev.artefacts.checkpoint import CheckpointError, save_checkpoint
from torchrl_saev.artefacts.game_video import FPS, GameVideo, VideoLogging, read_video
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.cli.checkpoint_network import load_checkpoint_network
from torchrl_saev.envs.atari import make_gym_atari_env
from torchrl_saev.models import A3CNetwork
from torchrl_saev.play import play, play_games
from torchrl_saev.training import background_testing
from torchrl_saev.training.config import EvalConfig
from torchrl_saev.training.testing_score import GymTestingPlayer, play_gym_games

COLOURS = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 255)]


def solid(colour, height=210, width=160) -> np.ndarray:
    return np.broadcast_to(np.array(colour, np.uint8), (height, width, 3)).copy()


def test_a_video_round_trip_keeps_frames_size_and_order(tmp_path):
    video = GameVideo(tmp_path / "v.part.mp4")
    for colour in COLOURS:
        for _ in range(5):
            video.add(solid(colour))
    path = video.finish(tmp_path / "v.mp4")
    assert not (tmp_path / "v.part.mp4").exists() and video.frames == 20
    clip = read_video(path)
    assert clip.shape == (1, 20, 3, 210, 160) and clip.dtype == torch.uint8
    # lossy H.264 on flat colours: each frame's mean colour within a few levels
    means = clip[0].float().mean(dim=(2, 3)).numpy()
    expected = np.repeat(np.array(COLOURS, np.float32), 5, axis=0)
    assert np.abs(means - expected).max() < 8, means
    assert read_video(path, max_frames=7).shape[1] == 7


class RandomPolicy(torch.nn.Module):
    def __init__(self, actions: int):
        super().__init__()
        self.actions = actions

    def forward(self, pixels):
        return torch.zeros(pixels.shape[0], self.actions)


def test_the_first_game_is_recorded_and_the_score_does_not_change(tmp_path):
    def scored(steps, video=None):
        env = make_gym_atari_env("Pong", noop_max=0)
        env.reset(seed=3)
        return play_gym_games(env, RandomPolicy(6), steps, torch.Generator().manual_seed(0), video)

    video = GameVideo(tmp_path / "pong.part.mp4")
    with_video, without = scored(2500, video), scored(2500)
    assert with_video == without and with_video.games >= 2
    # the reset's screen, then one per step to the first game's end: replaying exactly
    # those steps finishes that one game, with the video's score
    assert 700 < video.frames < 2500
    first = scored(video.frames - 1)
    assert (first.games, first.score) == (1, video.score) and video.score <= -19
    assert read_video(video.finish(tmp_path / "pong.mp4")).shape[1] == video.frames


def test_the_screen_is_the_max_of_the_last_two_raw_frames():
    env = make_gym_atari_env("MsPacman")
    env.reset(seed=0)
    for _ in range(30):
        env.step(0)
    first, last = env._screens
    screen = env.screen()
    assert screen.shape == (210, 160, 3) and screen.dtype == np.uint8
    np.testing.assert_array_equal(screen, np.maximum(first, last))


def test_a_test_writes_its_video_under_its_score_and_replaces_its_replay(tmp_path):
    run = RunDir(tmp_path)
    env = make_gym_atari_env("Pong", noop_max=0)
    player = GymTestingPlayer(env, RandomPolicy(6), seed=1)
    stale = run.video(400, 5)
    stale.parent.mkdir()
    stale.write_bytes(b"an earlier play of this test")
    run.video(40, 0).write_bytes(b"another step's")
    result = background_testing.play(
        player,
        background_testing.TestRequest(step=400, wall_time=0.0, steps=60, video_run=tmp_path),
    )
    # no game ended in 60 steps: the video and its name hold the running score
    assert (
        result.video
        == run.video(400, result.score.score)
        == tmp_path / "videos/step_400_score_0.mp4"
    )
    assert run.step_videos(400) == [result.video] and run.video(40, 0).exists()
    assert read_video(result.video).shape[1] == 61
    assert not run.video_draft(400).exists()


def test_without_a_video_the_test_writes_none(tmp_path):
    player = GymTestingPlayer(make_gym_atari_env("Pong"), RandomPolicy(6), seed=1)
    result = background_testing.play(
        player, background_testing.TestRequest(step=0, wall_time=0.0, steps=20)
    )
    assert result.video is None and not (tmp_path / "videos").exists()


class CapturingLogger:
    def __init__(self):
        self.videos = []

    def log_video(self, name, video, step=None, **kwargs):
        self.videos.append((name, video.shape, step, kwargs))


def test_the_logger_gets_the_first_minute_in_a_thread(tmp_path, monkeypatch):
    monkeypatch.setattr(game_video, "LOGGED_FRAMES", 12)
    video = GameVideo(tmp_path / "v.part.mp4")
    for i in range(30):
        video.add(solid((i * 8, 0, 0), 40, 32))
    path = video.finish(tmp_path / "v.mp4")
    logger = CapturingLogger()
    logging = VideoLogging(logger)
    logging.submit(path, 800)
    logging.join()
    assert logger.videos == [("test/video", (1, 12, 3, 40, 32), 800, {"fps": FPS})]


def test_tensorboard_receives_the_video(tmp_path):
    pytest.importorskip("moviepy.editor")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from torchrl.record.loggers import TensorboardLogger

    video = GameVideo(tmp_path / "v.part.mp4")
    for colour in COLOURS:
        video.add(solid(colour, 40, 32))
    path = video.finish(tmp_path / "v.mp4")
    logger = TensorboardLogger("run", log_dir=str(tmp_path / "tb"))
    assert game_video.takes_videos(logger)
    logging = VideoLogging(logger)
    logging.submit(path, 1600)
    logging.join()
    logger.experiment.close()
    events = EventAccumulator(str(tmp_path / "tb" / "run"), size_guidance={"images": 0})
    events.Reload()
    (image,) = events.Images("test/video")
    assert image.step == 1600 and (image.width, image.height) == (32, 40)
    assert image.encoded_image_string[:6] == b"GIF89a"


def test_settings_name_the_extra_and_the_one_env_player(monkeypatch):
    assert EvalConfig(video=True, num_envs=1).video_problem() is None
    assert EvalConfig(video=False, num_envs=4).video_problem() is None
    assert "eval.num_envs=4" in EvalConfig(video=True, num_envs=4).video_problem()
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import raises ImportError
    assert "pip install 'torchrl_saev[video]'" in EvalConfig(video=True).video_problem()
    assert EvalConfig(video=True).problems() == [EvalConfig(video=True).video_problem()]


@pytest.fixture
def pretrain_checkpoint(tmp_path):
    torch.manual_seed(0)
    network = A3CNetwork(6)
    state = {
        "network": network.state_dict(),
        "game": "Pong",
        "input_size": 88,
        "frame_stack": 4,
        "num_actions": 6,
        "pretrain": {"name": "sl", "label": "[SL]", "updates": 20},
        "update": 20,
        "config": {"env": {"noop_max": 30, "episodic_life": True}},
    }
    return save_checkpoint(state, tmp_path / "pre.pt"), network


def test_a_pretraining_checkpoint_plays_its_policy_head(pretrain_checkpoint, tmp_path, capsys):
    path, network = pretrain_checkpoint
    loaded = load_checkpoint_network(path)
    assert loaded.game == "Pong" and loaded.label == "[SL] 20 updates"
    for name, value in network.state_dict().items():
        assert torch.equal(loaded.network.state_dict()[name], value), name
    scores = play(path, 1, video=tmp_path / "out.mp4", greedy=True)
    printed = capsys.readouterr().out
    assert f"game 1: {scores[0]:g}" in printed and f"mean over 1 games: {scores[0]:g}" in printed
    assert scores[0] <= -19  # an untrained policy in Pong
    frames = read_video(tmp_path / "out.mp4").shape[1]
    assert f"({frames} frames)" in printed and frames > 700


def test_games_are_cut_at_the_step_cap_and_start_afresh(capsys):
    env = make_gym_atari_env("Pong")
    scores = play_games(env, RandomPolicy(6), 2, max_steps=50)
    lines = capsys.readouterr().out.splitlines()
    # a random Pong player loses its first point after about 60 steps
    assert scores == [0.0, 0.0]
    assert lines == ["game 1: 0 (cut at 50 steps)", "game 2: 0 (cut at 50 steps)"]
    assert not env.unwrapped.ale.game_over()


def test_a_run_directory_plays_its_training_checkpoint(tmp_path):
    run = RunDir(tmp_path / "run")
    state = {
        "network": A3CNetwork(9).state_dict(),
        "config": {
            "game": "MsPacman",
            "algo": {"name": "a3ctb_sil", "label": "A3CTB+SIL"},
            "env": {"input_size": 88},
        },
        "step": 100_000,
    }
    run.checkpoint.parent.mkdir(parents=True)
    save_checkpoint(state, run.checkpoint)
    loaded = load_checkpoint_network(run.path)
    assert (loaded.game, loaded.label, loaded.path) == (
        "MsPacman",
        "A3CTB+SIL step 100k",
        run.checkpoint,
    )


def test_weights_of_another_shape_name_the_file(tmp_path):
    network = A3CNetwork(6, frame_stack=2)
    state = {"network": network.state_dict(), "game": "Pong", "input_size": 88, "frame_stack": 4}
    path = save_checkpoint(state, tmp_path / "odd.pt")
    with pytest.raises(CheckpointError, match="odd.pt: its weights do not fit"):
        load_checkpoint_network(path)
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_checkpoint_network(tmp_path)


def test_the_play_command_reports_a_missing_checkpoint_in_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "torchrl_saev.play", str(tmp_path / "nothing")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        f"play: error: {tmp_path / 'nothing'}: no run directory, "
        + published.missing_message(tmp_path / "nothing")
    )


def test_wandb_receives_the_video_offline(tmp_path):
    pytest.importorskip("wandb", reason="the optional extra torchrl_saev[wandb]")
    pytest.importorskip("moviepy", reason="the optional extra torchrl_saev[video]")
    from torchrl_saev.loggers import LoggerSettings, make_logger

    video = GameVideo(tmp_path / "v.part.mp4")
    for colour in COLOURS:
        video.add(solid(colour, 40, 32))
    path = video.finish(tmp_path / "v.mp4")
    settings = LoggerSettings(backend="wandb", mode="offline")
    logger = make_logger(settings, "train", run_dir=tmp_path, log_dir=tmp_path / "logs")
    assert game_video.takes_videos(logger)
    logging = VideoLogging(logger)
    logging.submit(path, 1600)
    logging.join()
    logger.experiment.finish()
    (media,) = (tmp_path / "logs" / "wandb").glob(
        "offline-run-*/files/media/videos/test/video_*.mp4"
    )
    assert media.stat().st_size > 0
