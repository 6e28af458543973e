"""The typed settings are the configs' schema (Hydra's ConfigStore): a wrong type or an
unknown key fails at compose, naming its full key, and the commands' typed tree is the
library's own dataclasses."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from torchrl_saev.pretraining.config import PretrainSettings
from torchrl_saev.settings.checks import check_settings
from torchrl_saev.settings.errors import SettingsError
from torchrl_saev.settings.schema import (
    AlgoSettings,
    RunSettings,
    SILAlgoSettings,
    TransferSettings,
)
from torchrl_saev.settings.typed import ConfigError, typed_settings
from torchrl_saev.train import CONF_DIR
from torchrl_saev.training.config import EnvConfig, OptimConfig, SILConfig


def composed(*overrides: str, conf: str = CONF_DIR):
    with initialize_config_dir(config_dir=str(conf), version_base=None):
        return compose("config", overrides=["run_dir=r", *overrides])


def compose_error(*overrides: str, conf: str = CONF_DIR) -> str:
    with pytest.raises(ConfigCompositionException) as info:
        composed(*overrides, conf=conf)
    return f"{info.value} {info.value.__cause__}"


@pytest.mark.parametrize(
    ("override", "key", "expected"),
    [
        ("optim.lr=fast", "optim.lr", "Float"),
        ("total_steps=1.5", "total_steps", "Integer"),
        ("eval.num_envs=two", "eval.num_envs", "Integer"),
        ("pretrain.updates=many", "pretrain.updates", "Integer"),
        ("transfer.kl_coeff=strong", "transfer.kl_coeff", "Float"),
        ("algo.sil.capacity=big", "algo.sil.capacity", "Integer"),
        ("env.episodic_life=maybe", "env.episodic_life", "not a valid bool"),
    ],
)
def test_a_wrong_type_fails_at_compose_naming_its_full_key(override, key, expected):
    message = compose_error("algo=a3ctb_sil", override)
    assert f"full_key: {key}" in message and expected in message, message


def test_an_unknown_key_in_a_yaml_file_fails_at_compose(tmp_path):
    conf = tmp_path / "conf"
    shutil.copytree(CONF_DIR, conf, ignore=shutil.ignore_patterns("__pycache__"))
    (conf / "exp" / "typo.yaml").write_text("# @package _global_\noptim:\n  lrr: 1.0e-3\n")
    message = compose_error("+exp=typo", conf=conf)
    assert "Key 'lrr' not in 'OptimConfig'" in message and "full_key: optim.lrr" in message
    (conf / "algo" / "mine.yaml").write_text(
        "defaults:\n  - _schema\n  - _self_\nname: mine\nlabel: Mine\ntransformd: true\n"
    )
    message = compose_error("algo=mine", conf=conf)
    assert "Key 'transformd' not in 'AlgoSettings'" in message, message


def test_a_key_added_with_plus_is_refused_before_any_work(tmp_path):
    cfg = composed("+exp=smoke", f"run_dir={tmp_path / 'run'}", "+optim.lrr=1")
    with pytest.raises(ConfigError, match=r"^optim\.lrr: Key 'lrr' not in 'OptimConfig'$"):
        typed_settings(cfg)
    with pytest.raises(SettingsError) as info:
        check_settings(cfg)
    assert info.value.problems == ["optim.lrr: Key 'lrr' not in 'OptimConfig'"]


@pytest.mark.parametrize("game", ["Pong", "MsPacman"])
def test_the_typed_tree_holds_the_librarys_dataclasses_with_the_papers_values(game):
    s = typed_settings(composed(f"game={game}", "algo=a3ctb_sil", "pretrain=sl_v_ae"))
    assert type(s) is RunSettings and type(s.optim) is OptimConfig and type(s.env) is EnvConfig
    assert type(s.algo) is SILAlgoSettings and type(s.algo.sil) is SILConfig
    assert (s.algo.sil.capacity, s.algo.sil.minibatches, s.algo.sil.value_coeff) == (
        1_000_000,
        4,
        0.5,
    )
    assert type(s.pretrain) is PretrainSettings and type(s.transfer) is TransferSettings
    assert s.pretrain.betas == (0.9, 0.999) and s.pretrain.holdout_episodes == ()
    assert s.optim.eps == {"Pong": 1e-4, "MsPacman": 1e-5}[game]  # the per-game resolver
    assert s.demos.episodes == {"Pong": [1, 2, 3, 4, 5, 6], "MsPacman": list(range(1, 9))}[game]
    space = s.return_space()
    assert (space.gamma, space.transformed, space.clip_rewards) == (0.99, True, False)

    plain = typed_settings(composed("algo=a3c", "optim.lr=1"))
    assert type(plain.algo) is AlgoSettings and plain.algo.sil == {"enabled": False}
    assert plain.sil == SILConfig(enabled=False)
    # an experiment's SIL key composes with an algo without SIL (+sweep=fig1_baselines)
    mspacman = typed_settings(composed("+exp=mspacman", "algo=a3c"))
    assert mspacman.algo.sil == {"enabled": False, "load_demos": True}
    assert mspacman.sil == SILConfig(enabled=False, load_demos=True)
    assert plain.optim.lr == 1.0 and isinstance(plain.optim.lr, float)
    assert plain.return_space().clip_rewards is True


def test_a_stored_config_takes_the_defaults_of_the_keys_added_since():
    stored = OmegaConf.to_container(composed("algo=a3ctb_sil", "pretrain=sl_v_ae"), resolve=True)
    for group, key in [("transfer", "kl_target"), ("demos", "verify"), ("demos", "source")]:
        del stored[group][key]
    del stored["pretrain"]["reconstruction_reduction"]
    s = typed_settings(stored)
    assert s.transfer.kl_target is None and s.demos.verify is True and s.demos.source is None
    # the reduction these runs were trained with, not the schema's default
    assert s.pretrain.reconstruction_reduction == "sum"
    assert type(s.algo) is SILAlgoSettings
    stored["algo"] = {"name": "a3c", "label": "A3C", "sil": {"enabled": False}}
    assert type(typed_settings(stored).algo) is AlgoSettings


CONF = Path(CONF_DIR)


def _keys(*files: str) -> set[str]:
    found: set[str] = set()
    for name in files:
        data = yaml.safe_load((CONF / name).read_text()) or {}
        found |= set(data) - {"defaults", "hydra"}
    return found


def _fields(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def test_each_schema_has_exactly_the_keys_of_its_yaml_files():
    """A schema field that no file sets would add a key to every composed config; a
    file's key that no field has fails at compose."""
    groups = {"algo", "pretrain", "transfer"}
    assert _keys("config.yaml") == _fields(RunSettings) - groups
    root = yaml.safe_load((CONF / "config.yaml").read_text())
    nested = [f for f in dataclasses.fields(RunSettings) if f.name not in groups]
    nested = [f for f in nested if f.default_factory is not dataclasses.MISSING]
    assert {f.name for f in nested} == {k for k, v in root.items() if isinstance(v, dict)} - {
        "hydra"
    }
    for f in nested:
        assert set(root[f.name]) == _fields(f.default_factory), f.name
    assert _keys("algo/a3c.yaml") == _fields(AlgoSettings) == _keys("algo/a3ctb.yaml")
    assert _keys("algo/a3c_sil.yaml", "algo/_sil.yaml") == _fields(SILAlgoSettings)
    sil = yaml.safe_load((CONF / "algo/_sil.yaml").read_text())["sil"]
    assert set(sil) == _fields(SILConfig)
    for option in ["none", "sl", "sl_v", "sl_v_ae", "ae"]:
        assert _keys("pretrain/_base.yaml", f"pretrain/{option}.yaml") == _fields(
            PretrainSettings
        ), option
    for option in ["all", "no_fc"]:
        assert _keys("transfer/_base.yaml", f"transfer/{option}.yaml") == _fields(
            TransferSettings
        ), option
