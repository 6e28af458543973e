"""``optim.anneal_steps``: the learning rate's schedule length, fixed when a run starts.

The expected rates are the paper's formula written out, lr0 * (1 - step / N), not the
library's ``annealed_lr``.
"""

from __future__ import annotations

import pytest
from cartpole import cartpole_parts

from torchrl_saev.training.config import (
    CollectorConfig,
    EvalConfig,
    LoggerConfig,
    OptimConfig,
    TrainerConfig,
)
from torchrl_saev.training.resume import ResumeError, same_run_changes
from torchrl_saev.training.trainer import Trainer

LR = 7e-4


def trainer(run_dir, total_steps: int, anneal_steps: int | None) -> Trainer:
    config = TrainerConfig(
        run_dir=str(run_dir),
        total_steps=total_steps,
        optim=OptimConfig(kind="tf", lr=LR, anneal_steps=anneal_steps, compile_step=False),
        collector=CollectorConfig(num_actors=2, num_workers=1, t_max=20),
        eval=EvalConfig(interval=400, steps=50, at_start=False, background=False),
        logger=LoggerConfig(log_interval=40),
        config={"total_steps": total_steps, "optim": {"anneal_steps": anneal_steps}},
    )
    return Trainer(config, cartpole_parts())


def logged_lr(run_dir) -> dict[int, float]:
    path = run_dir / "logs" / "train" / "scalars" / "train" / "lr.csv"
    rows = (line.split(",") for line in path.read_text().splitlines())
    return {int(step): float(lr) for step, lr in rows}


def expected(step_before_update: int, horizon: int) -> float:
    return LR * max(0.0, 1.0 - step_before_update / horizon)


@pytest.mark.parametrize("anneal_steps", [None, 10_000])
def test_a_resume_with_more_steps_keeps_the_schedule_it_started_with(tmp_path, anneal_steps):
    horizon = anneal_steps or 400  # null: the total_steps the run started with
    trainer(tmp_path, 400, anneal_steps).train()
    resumed = trainer(tmp_path, 800, anneal_steps)
    resumed.resume(tmp_path)
    assert resumed.anneal_steps == horizon
    resumed.train()
    lrs = logged_lr(tmp_path)
    # the lr logged at step s was set before the update of the batch that reached s
    # (2 actors x 20 steps = 40 per batch)
    assert sorted(lrs)[-1] == 800
    for step, lr in lrs.items():
        assert lr == pytest.approx(expected(step - 40, horizon), abs=1e-12), step
    if anneal_steps is None:  # past its 400 steps the run trains at lr 0
        assert lrs[800] == 0.0
    else:
        assert lrs[800] == pytest.approx(LR * (1 - 760 / 10_000))


def test_another_anneal_steps_is_refused_on_resume():
    with pytest.raises(ResumeError, match="optim.anneal_steps"):
        same_run_changes(
            {"optim.anneal_steps": 50_000_000}, {"optim.anneal_steps": None}, "run", "config.yaml"
        )
