"""Per-game settings (Pong's RMSProp epsilon, the paper's demo ids) follow ``game=...``."""

from __future__ import annotations

import copy

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, OmegaConf

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.data import demo_episodes
from torchrl_saev.envs.games import UnknownGameError, resolve_game
from torchrl_saev.pretrain import pretrain_job
from torchrl_saev.train import CONF_DIR, resume_train_config, trainer_config

PONG, MSPACMAN = [1, 2, 3, 4, 5, 6], [1, 2, 3, 4, 5, 6, 7, 8]


def config(*overrides: str) -> DictConfig:
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        return compose("config", overrides=["run_dir=unused", *overrides])


def resolved(*overrides: str) -> dict:
    return OmegaConf.to_container(config(*overrides), resolve=True)


@pytest.mark.parametrize(
    ("overrides", "eps", "episodes"),
    [
        (["game=Pong"], 1e-4, PONG),
        (["game=pong"], 1e-4, PONG),
        (["game=PongNoFrameskip-v4"], 1e-4, PONG),
        (["game=MsPacman"], 1e-5, MSPACMAN),
        (["game=Breakout"], 1e-5, None),  # no entries: the defaults
        (["game=Pong", "optim.eps=3e-5", "demos.episodes=[2,4]"], 3e-5, [2, 4]),
        (["+exp=pong"], 1e-4, PONG),
        (["+exp=mspacman"], 1e-5, MSPACMAN),
        (["+exp=smoke"], 1e-4, PONG),
        (["+exp=smoke", "game=MsPacman"], 1e-5, MSPACMAN),
    ],
)
def test_settings_follow_the_game_and_the_command_line_wins(overrides, eps, episodes):
    cfg = resolved(*overrides)
    assert cfg["optim"]["eps"] == pytest.approx(eps)
    assert cfg["demos"]["episodes"] == episodes


def test_the_stored_config_shows_the_values_used(tmp_path):
    cfg = config("game=pong")
    OmegaConf.resolve(copy.deepcopy(cfg))  # as `--cfg job --resolve` does: a list must fit a node
    run = RunDir(tmp_path / "run")
    run.write_config(trainer_config(cfg).config)  # what the trainer stores
    text = run.config.read_text()
    assert "${" not in text
    stored = OmegaConf.load(run.config)
    assert stored.optim.eps == pytest.approx(1e-4) and list(stored.demos.episodes) == PONG

    # resuming reads the stored values, with the command line's on top
    overrides = ["total_steps=10", "optim.eps=2e-5"]
    resumed = resume_train_config(config(f"resume={run.path}"), overrides)
    assert resumed.optim.eps == pytest.approx(2e-5) and list(resumed.demos.episodes) == PONG


@pytest.mark.parametrize("game", ["Pong", "MsPacman"])
def test_the_pretraining_cache_key_is_unchanged(game):
    # before the per-game table, demos.episodes was null and demo_episodes fell back
    # to the paper's ids: the same key, so the caches stay valid
    new = config(f"game={game}", "pretrain=sl_v_ae")
    old = config(f"game={game}", "pretrain=sl_v_ae", "demos.episodes=null")
    assert (
        demo_episodes(new.game, new.demos.episodes)
        == demo_episodes(old.game, old.demos.episodes)
        == (PONG if game == "Pong" else MSPACMAN)
    )
    assert pretrain_job(new).key() == pretrain_job(old).key()


def test_an_unknown_game_fails_with_resolve_games_error():
    cfg = config("game=Foo")
    assert resolved("game=Foo")["optim"]["eps"] == pytest.approx(1e-5)
    with pytest.raises(UnknownGameError, match="unknown Atari game 'Foo'"):
        resolve_game(cfg.game)
