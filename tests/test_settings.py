"""Settings that cannot work are refused before any work, all at once, naming key and value."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

from torchrl_saev.pretrain import pretrain_job
from torchrl_saev.settings.checks import SettingsError, check_pretrain_settings, check_settings
from torchrl_saev.train import CONF_DIR
from torchrl_saev.training.config import EvalConfig, TrainerConfig
from torchrl_saev.training.trainer import Trainer

REPO = Path(__file__).resolve().parents[1]
NO_CUDA = pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a CUDA device")


def config(tmp_path, *overrides: str) -> DictConfig:
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        return compose(
            "config", overrides=[f"run_dir={tmp_path / 'run'}", "+exp=smoke", *overrides]
        )


def problems(tmp_path, *overrides: str) -> list[str]:
    with pytest.raises(SettingsError) as info:
        check_settings(config(tmp_path, *overrides))
    return info.value.problems


def test_the_shipped_configs_pass(tmp_path):
    check_settings(config(tmp_path))
    check_settings(config(tmp_path, "pretrain=sl_v_ae", "algo=a3ctb_sil", "transfer=no_fc"))
    assert (tmp_path / "run").is_dir()  # created by the check


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["total_steps=-100"], "total_steps=-100: must be a positive integer"),
        (["total_steps=0"], "total_steps=0: must be a positive integer"),
        (["eval.interval=0"], "eval.interval=0: must be a positive integer"),
        (["eval.interval=-5"], "eval.interval=-5: must be a positive integer"),
        (["eval.steps=0"], "eval.steps=0: must be a positive integer"),
        (["eval.num_envs=0"], "eval.num_envs=0: must be a positive integer"),
        (["collector.t_max=0"], "collector.t_max=0: must be a positive integer"),
        (["collector.num_workers=0"], "collector.num_workers=0: must be a positive integer"),
        (["collector.num_actors=-4"], "collector.num_actors=-4: must be a positive integer"),
        (
            ["collector.num_actors=3", "collector.num_workers=2"],
            "collector.num_actors=3 must be a positive multiple of collector.num_workers=2",
        ),
        (["device=tpu"], "device=tpu: not a device; use cpu, cuda, cuda:<index> or mps"),
        (["game=Pongg"], "game=Pongg: unknown Atari game 'Pongg'; closest valid names: Pong"),
        (
            ["algo=a3c_sil", "algo.sil.mode=sync"],
            "algo.sil.mode=sync: expected async or interleaved",
        ),
        (["optim.kind=adam"], "optim.kind=adam: expected tf or torch"),
        (["optim.lr=0"], "optim.lr=0: must be > 0"),
        (["optim.eps=-1e-5"], "optim.eps=-1e-05: must be > 0"),
        (["optim.alpha=1.5"], "optim.alpha=1.5: must be in [0, 1)"),
        (["transfer.mode=some"], "transfer.mode=some: expected all or no_fc"),
        (["transfer.normalize_fc2=maybe"], "transfer.normalize_fc2=maybe: expected auto, true"),
        (["pretrain=sl", "pretrain.updates=0"], "pretrain.updates=0: must be a positive integer"),
        (["pretrain=sl", "pretrain.batch_size=-1"], "pretrain.batch_size=-1: must be a positive"),
        (
            ["pretrain=sl_v_ae", "pretrain.reconstruction_reduction=max"],
            "pretrain.reconstruction_reduction=max: expected mean or sum",
        ),
        (
            ["pretrain=sl_v", "pretrain.value_loss=under"],
            "pretrain.value_loss=under: expected squared or overestimate",
        ),
        (["pretrain=sl", "game=Breakout"], "demos.episodes=None: the paper has no"),
        (
            ["transfer.square_avg_floor_steps=-5"],
            "transfer.square_avg_floor_steps=-5: must be a positive integer",
        ),
        (
            ["transfer.square_avg_floor_steps=1000", "optim.kind=torch"],
            "transfer.square_avg_floor_steps=1000: floors RMSpropTF's mean square",
        ),
        (["transfer.kl_target=0.02"], "transfer.kl_target=0.02: adapts the KL penalty"),
        (
            ["transfer.kl_target=0.02", "transfer.kl_coeff=1", "transfer.kl_decay_steps=1000"],
            "transfer.kl_target=0.02: adapts the coefficient that transfer.kl_decay_steps=1000",
        ),
        (["transfer.demo_coeff=-1"], "transfer.demo_coeff=-1: must be >= 0"),
        (
            ["transfer.demo_coeff=0.5", "algo=a3ctb_sil"],
            "transfer.demo_coeff=0.5: learns from the demonstrations in SIL's memory",
        ),
        (["logger.backend=neptune"], "logger.backend=neptune: expected csv, tensorboard, wandb or"),
    ],
)
def test_a_bad_setting_is_named_with_its_value_and_what_is_allowed(tmp_path, overrides, expected):
    found = problems(tmp_path, *overrides)
    assert len(found) == 1 and found[0].startswith(expected), found


def test_pretrain_keys_are_not_checked_without_pretraining(tmp_path):
    check_settings(config(tmp_path, "pretrain.updates=0"))


@NO_CUDA
@pytest.mark.parametrize("key", ["device", "collector.device"])
def test_cuda_without_a_gpu_is_said_in_our_words(tmp_path, key):
    assert problems(tmp_path, f"{key}=cuda:0") == [
        f"{key}=cuda:0: no CUDA device is available on this machine "
        f"(torch.cuda.is_available() is False); use {key}=cpu"
    ]


def test_tensorboard_without_the_package_names_the_extra(tmp_path, monkeypatch):
    find_spec = importlib.util.find_spec  # the dev extra installs tensorboard: hide it
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "tensorboard" else find_spec(name, *a),
    )
    (found,) = problems(tmp_path, "logger.backend=tensorboard")
    assert "tensorboard package is not installed" in found
    assert "torchrl_saev[tensorboard]" in found


def test_an_unwritable_run_dir_is_named_with_the_os_error(tmp_path):
    (tmp_path / "file").write_text("")
    run_dir = tmp_path / "file" / "run"  # under a file: fails even for root
    (found,) = problems(tmp_path, f"run_dir={run_dir}")
    assert found.startswith(f"run_dir={run_dir}: cannot write a file there (")


def test_every_problem_is_listed_at_once_one_per_line(tmp_path):
    overrides = ["total_steps=-100", "eval.interval=0", "optim.kind=adam", "game=Pongg"]
    with pytest.raises(SettingsError) as info:
        check_settings(config(tmp_path, *overrides))
    assert len(info.value.problems) == 4
    lines = str(info.value).splitlines()
    assert lines[0] == "4 invalid setting(s):"
    assert sorted(line.strip().split(":")[0] for line in lines[1:]) == sorted(overrides)
    assert isinstance(info.value, ValueError)


def test_a_trainer_built_without_the_entry_point_refuses_a_zero_interval(tmp_path):
    # library users who build a Trainer themselves: the loop would never leave step 0
    with pytest.raises(SettingsError, match="eval.interval=0"):
        Trainer(TrainerConfig(str(tmp_path), eval=EvalConfig(interval=0)), parts=None)


def test_the_pretrain_entry_checks_its_own_keys(tmp_path):
    cfg = config(tmp_path, "pretrain=sl", "pretrain.updates=0", "device=tpu", "game=Pongg")
    with pytest.raises(SettingsError) as info:
        check_pretrain_settings(cfg)
    assert [p.split(":")[0] for p in info.value.problems] == [
        "pretrain.updates=0",
        "game=Pongg",
        "device=tpu",
    ]
    with pytest.raises(SettingsError, match="pretrain=none: choose a pre-training"):
        check_pretrain_settings(config(tmp_path))
    # a pre-training job built without the entry point checks the pretrain keys too
    with pytest.raises(ValueError, match="pretrain.batch_size=0"):
        pretrain_job(config(tmp_path, "pretrain=ae", "pretrain.batch_size=0"))


def _train(tmp_path, *overrides: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env["TORCHRL_SAEV_CACHE"] = str(tmp_path / "cache")
    env["TORCHRL_SAEV_DEMO_CACHE"] = str(tmp_path / "memmap")
    cmd = [sys.executable, "-m", "torchrl_saev.train", "+exp=smoke", f"run_dir={tmp_path / 'run'}"]
    # the old code pre-trained for minutes here (then hung for eval.interval=0)
    return subprocess.run(
        [*cmd, *overrides], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240
    )


def test_a_zero_eval_interval_fails_before_pretraining(tmp_path):
    proc = _train(tmp_path, "eval.interval=0", "pretrain=sl")
    assert proc.returncode != 0
    assert "eval.interval=0: must be a positive integer" in proc.stderr
    assert not (tmp_path / "cache").exists() and not (tmp_path / "memmap").exists()
    assert not (tmp_path / "run" / "pretrain").exists()
    assert not (tmp_path / "run" / "checkpoints").exists()
    # the failure is recorded for `report --status`
    assert "eval.interval=0" in (tmp_path / "run" / "failed.txt").read_text()


def test_negative_total_steps_fail_with_a_message(tmp_path):
    proc = _train(tmp_path, "total_steps=-100")
    assert proc.returncode != 0
    assert "total_steps=-100: must be a positive integer" in proc.stderr
