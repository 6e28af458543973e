"""Resume continues the same run: run-defining keys are refused, others recorded;
paths follow a copied run directory; the logger CSVs are rewound to the checkpoint."""

from __future__ import annotations

import shutil

import pytest
import yaml
from cartpole import cartpole_parts
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, OmegaConf
from train_runs import train

from torchrl_saev.artefacts.checkpoint import load_checkpoint
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.train import CONF_DIR, resume_train_config, trainer_config
from torchrl_saev.training import background_testing as bt
from torchrl_saev.training.trainer import Trainer


def scalar_steps(path) -> list[int]:
    # read here, not with torchrl_saev's reader: these tests must fail on code without it
    return [int(line.split(",")[0]) for line in path.read_text().splitlines()]


def config(*overrides: str) -> DictConfig:
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        return compose("config", overrides=["run_dir=unused", *overrides])


def stored_run(path, *overrides: str) -> RunDir:
    run = RunDir(path)
    run.write_config(OmegaConf.to_container(config(f"run_dir={path}", *overrides), resolve=True))
    return run


@pytest.mark.parametrize(
    ("override", "key", "old", "new"),
    [
        ("game=SpaceInvaders", "game", "'Pong'", "'SpaceInvaders'"),
        ("seed=3", "seed", "0", "3"),
        ("algo.name=a3c", "algo.name", "'a3ctb'", "'a3c'"),
        ("loss.gamma=0.9", "loss.gamma", "0.99", "0.9"),
        ("env.input_size=84", "env.input_size", "88", "84"),
        ("optim.kind=torch", "optim.kind", "'tf'", "'torch'"),
        ("collector.num_actors=8", "collector.num_actors", "16", "8"),
    ],
)
def test_resume_refuses_a_run_defining_change(tmp_path, override, key, old, new):
    run = stored_run(tmp_path / "run")
    before = run.config.read_bytes()
    with pytest.raises(ValueError) as err:
        resume_train_config(config(f"resume={run.path}"), [override])
    assert f"{key}: stored {old}, this run {new}" in str(err.value)
    assert run.config.read_bytes() == before
    assert not (run.path / "resume_history.yaml").exists()


def test_resume_records_the_allowed_changes(tmp_path):
    run = stored_run(tmp_path / "run", "algo=a3ctb_sil")
    overrides = ["total_steps=10", "eval.steps=50", "collector.num_workers=3", "game=pong"]
    overrides += ["algo=a3ctb_sil", "algo.sil.mode=interleaved"]
    resumed = resume_train_config(config(f"resume={run.path}"), overrides)
    assert resumed.total_steps == 10 and resumed.collector.num_workers == 3
    # another spelling of the same game is no change
    resume_train_config(config(f"resume={run.path}"), ["total_steps=20"])
    history = yaml.safe_load((run.path / "resume_history.yaml").read_text())
    assert [h["changed"] for h in history] == [
        {
            "algo.sil.mode": {"from": "async", "to": "interleaved"},
            "collector.num_workers": {"from": 1, "to": 3},
            "eval.steps": {"from": 125_000, "to": 50},
            "total_steps": {"from": 50_000_000, "to": 10},
        },
        {"total_steps": {"from": 50_000_000, "to": 20}},
    ]


def test_a_copied_run_logs_into_its_own_directory(tmp_path):
    original = stored_run(tmp_path / "run")
    shutil.copytree(original.path, tmp_path / "copy")
    resumed = resume_train_config(config(f"resume={tmp_path / 'copy'}"), [])
    assert resumed.logger.dir == str(tmp_path / "copy" / "logs")
    # a logger.dir outside the run directory stays where it was
    elsewhere = stored_run(tmp_path / "other", f"logger.dir={tmp_path / 'shared_logs'}")
    shutil.copytree(elsewhere.path, tmp_path / "other_copy")
    resumed = resume_train_config(config(f"resume={tmp_path / 'other_copy'}"), [])
    assert resumed.logger.dir == str(tmp_path / "shared_logs")


def cartpole_trainer(run_dir, *overrides: str) -> Trainer:
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose("config", overrides=[f"run_dir={run_dir}", "algo=a3c", *overrides])
    return Trainer(trainer_config(cfg), cartpole_parts())


def test_resume_refuses_a_checkpoint_of_another_run(tmp_path):
    cartpole_trainer(tmp_path, "game=Pong").save()
    with pytest.raises(ValueError, match="game: checkpoint .* 'Pong', this run 'Breakout'"):
        cartpole_trainer(tmp_path, "game=Breakout").resume(tmp_path)
    cartpole_trainer(tmp_path, "game=pong", "total_steps=10").resume(tmp_path)


def write_scalars(logger_dir, name: str, text: str) -> None:
    path = logger_dir / "train" / "scalars" / f"{name}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


@pytest.mark.parametrize("scored", [True, False])
def test_resume_rewinds_the_logger_csvs_to_the_checkpoint(tmp_path, scored):
    first = cartpole_trainer(tmp_path)
    first.step, first.next_eval = 400, 800
    first.save()
    if scored:
        first.run_dir.append_score(400, 1.0, 1, 0.0)
    logs = tmp_path / "logs"
    # killed at step 640: training rows after the checkpoint, a cut last line
    write_scalars(logs, "train/lr", "200,0.1\n400,0.1\n600,0.1\n640,0.0")
    write_scalars(logs, "test/score", "0,1.0\n400,1.0\n")
    cartpole_trainer(tmp_path).resume(tmp_path)
    scalars = logs / "train" / "scalars"
    assert scalar_steps(scalars / "train" / "lr.csv") == [200, 400]
    # the test of step 400 stays only if scores.csv has it; else it is played again
    assert scalar_steps(scalars / "test" / "score.csv") == ([0, 400] if scored else [0])


def file_sizes(folder) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_size for p in folder.rglob("*") if p.is_file()}


@pytest.mark.slow
def test_resuming_a_copied_run_leaves_the_original_alone(tmp_path):
    original = tmp_path / "run"
    train("+exp=smoke", f"run_dir={original}", "total_steps=400", "eval.interval=400", cwd=tmp_path)
    copy = tmp_path / "copy"
    shutil.copytree(original, copy)
    before = file_sizes(original)
    train(f"resume={copy}", "total_steps=800", cwd=tmp_path)
    assert file_sizes(original) == before
    assert scalar_steps(copy / "logs" / "train" / "scalars" / "test" / "score.csv") == [400, 800]
    lr = scalar_steps(copy / "logs" / "train" / "scalars" / "train" / "lr.csv")
    assert lr[-1] > 400 and lr == sorted(set(lr))


class SlowTesting:
    """The test of step 400 still playing when the checkpoint of step 800 is due."""

    def __init__(self):
        score = bt.TestingScore(1.0, 1, 10)
        self.playing = [bt.TestResult(bt.TestRequest(400, 0.0, 10), score, 0.1)]

    def poll(self) -> list[bt.TestResult]:
        return []

    def wait(self) -> list[bt.TestResult]:
        done, self.playing = self.playing, []
        return done

    def submit(self, request: bt.TestRequest, network) -> None:
        pass


def test_a_checkpoint_is_written_after_the_earlier_scores(tmp_path):
    # a resume plays the checkpoint's own test again, not those before it: they must
    # be in scores.csv, or a kill leaves a gap
    trainer = cartpole_trainer(tmp_path)
    trainer.logger = trainer._make_logger()
    trainer.testing = SlowTesting()
    trainer.step = 800
    trainer._evaluate_and_save()
    assert trainer.run_dir.score_steps() == [400]
    assert load_checkpoint(trainer.run_dir.checkpoint)["step"] == 800


def test_resume_purges_the_tensorboard_events_after_the_checkpoint(tmp_path):
    event_accumulator = pytest.importorskip(
        "tensorboard.backend.event_processing.event_accumulator",
        reason="tensorboard is the optional extra torchrl_saev[tensorboard]",
    )
    first = cartpole_trainer(tmp_path, "logger.backend=tensorboard")
    first.logger = first._make_logger()
    for step in (100, 200, 300, 400, 500):
        first.logger.log_scalar("train/x", float(step), step=step)
    first.step, first.next_eval = 300, 1000
    first.save()  # the run is killed at 500, its checkpoint is at 300
    first.logger.experiment.close()
    second = cartpole_trainer(tmp_path, "logger.backend=tensorboard")
    second.resume(tmp_path)
    second.logger = second._make_logger()
    for step in (400, 500):
        second.logger.log_scalar("train/x", -float(step), step=step)
    second.logger.experiment.close()
    events = event_accumulator.EventAccumulator(str(tmp_path / "logs" / "train"))
    events.Reload()
    scalars = [(e.step, e.value) for e in events.Scalars("train/x")]
    assert scalars == [(100, 100.0), (200, 200.0), (300, 300.0), (400, -400.0), (500, -500.0)]
