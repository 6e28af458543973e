"""The trainer's small parts: episode queue, actor index, optimizer schedule, run files."""

from __future__ import annotations

import copy

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import GymEnv, SerialEnv, TransformedEnv

from torchrl_saev.artefacts.checkpoint import remove_stale_temps
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.envs.reward_shift import RewardShift
from torchrl_saev.training.actor_index import ActorIndex
from torchrl_saev.training.collector import actors_per_worker
from torchrl_saev.training.config import OptimConfig
from torchrl_saev.training.episodes import EpisodeQueue
from torchrl_saev.training.optim import annealed_lr, set_lr
from torchrl_saev.training.shared_parameters import SharedParameters


def segment(actor: int, start: int, done_at: list[int], t_max: int = 5) -> TensorDict:
    """A fake collector segment whose frames encode the global step number."""
    steps = torch.arange(start, start + t_max)
    pixels = steps.view(-1, 1, 1, 1).expand(t_max, 4, 2, 2).to(torch.uint8).clone()
    pixels[:, :-1] = 255  # only the newest frame of the stack is meant to be kept
    done = torch.zeros(t_max, 1, dtype=torch.bool)
    done[done_at] = True
    return TensorDict(
        {
            "pixels": pixels,
            "action": steps % 3,
            "actor_id": torch.full((t_max,), actor),
            "next": {"reward": steps.float().unsqueeze(-1), "done": done, "terminated": done},
        },
        [t_max],
    )


def test_episode_queue_joins_an_actors_segments_and_splits_at_done():
    q = EpisodeQueue()
    assert q.add_segment(segment(0, 0, [])) == 0
    assert q.add_segment(segment(1, 100, [1])) == 1
    assert q.add_segment(segment(0, 5, [2])) == 1
    episodes = q.drain()
    assert [e.shape[0] for e in episodes] == [2, 8]
    first, second = episodes
    assert first["reward"].tolist() == [100.0, 101.0]
    assert second["pixels"][:, 0, 0].tolist() == list(range(8))
    assert second["action"].tolist() == [i % 3 for i in range(8)]
    assert second["terminated"].tolist() == [False] * 7 + [True]
    # actor 0 continues with steps 8, 9 of its next episode; actor 1 with 102..104
    q.add_segment(segment(0, 10, [0]))
    (third,) = q.drain()
    assert third["reward"].tolist() == [8.0, 9.0, 10.0]


def test_episode_queue_drops_the_oldest_when_full():
    q = EpisodeQueue(maxsize=2)
    for i in range(3):
        q.add_segment(segment(i, 10 * i, [4]))
    assert q.dropped == 1
    assert [e["reward"][0].item() for e in q.drain()] == [10.0, 20.0]


def test_actor_index_tags_each_env():
    env = TransformedEnv(SerialEnv(2, lambda: GymEnv("CartPole-v1")), ActorIndex(first=6))
    rollout = env.rollout(3)
    assert rollout["actor_id"][:, 0].tolist() == [6, 7]
    assert rollout["next", "actor_id"][:, -1].tolist() == [6, 7]
    env.close()


def test_reward_shift_adds_c_sign_r():
    shift = RewardShift(2.0)
    out = shift._apply_transform(torch.tensor([-3.0, 0.0, 10.0]))
    assert out.tolist() == [-5.0, 0.0, 12.0]


def test_actors_per_worker_requires_an_even_split():
    assert actors_per_worker(16, 2) == 8
    with pytest.raises(ValueError, match="num_actors=16 must be a positive multiple"):
        actors_per_worker(16, 3)


def test_lr_anneals_linearly_to_zero():
    assert annealed_lr(7e-4, 0, 100) == pytest.approx(7e-4)
    assert annealed_lr(7e-4, 25, 100) == pytest.approx(5.25e-4)
    assert annealed_lr(7e-4, 150, 100) == 0.0
    assert annealed_lr(7e-4, 50, 100, anneal=False) == pytest.approx(7e-4)


def test_shared_parameters_apply_a_clipped_rmsprop_step():
    torch.manual_seed(0)
    model = torch.nn.Linear(3, 2)
    reference = copy.deepcopy(model)
    net = SharedParameters(
        model.parameters(), torch.optim.RMSprop(model.parameters(), lr=0.1, alpha=0.99), 0.5
    )
    x = torch.randn(4, 3)
    norm = net.apply((model(x) ** 2).sum())

    ref_opt = torch.optim.RMSprop(reference.parameters(), lr=0.1, alpha=0.99)
    (reference(x) ** 2).sum().backward()
    ref_norm = torch.nn.utils.clip_grad_norm_(reference.parameters(), 0.5)
    ref_opt.step()
    assert norm == pytest.approx(float(ref_norm))
    assert norm > 0.5  # so the clip did something
    for p, q in zip(model.parameters(), reference.parameters(), strict=True):
        torch.testing.assert_close(p, q)
        assert p.grad is None
    assert net.updates == 1


def test_remove_stale_temps(tmp_path):
    (tmp_path / ".last.pt.abc.tmp").write_bytes(b"torn")
    (tmp_path / "last.pt").write_bytes(b"kept")
    assert [p.name for p in remove_stale_temps(tmp_path)] == [".last.pt.abc.tmp"]
    assert [p.name for p in tmp_path.iterdir()] == ["last.pt"]


def test_run_dir_scores_and_truncation(tmp_path):
    run = RunDir(tmp_path / "run")
    for step, score in [(0, -21.0), (100, -20.5), (200, -19.0)]:
        run.append_score(step, score, 2, 1.5)
    run.truncate_scores(100)
    lines = run.scores.read_text().splitlines()
    assert lines == ["step,score,games,wall_time", "0,-21,2,1.5", "100,-20.5,2,1.5"]
    with open(run.scores, "a") as f:
        f.write("100,-3")  # a row a crash cut short
    run.truncate_scores(100)
    assert run.scores.read_text().splitlines() == lines


def test_compiled_rmsprop_step_matches_eager_while_the_lr_anneals():
    torch.manual_seed(0)
    model = torch.nn.Linear(6, 3)
    reference = copy.deepcopy(model)
    cfg = OptimConfig(kind="torch", lr=7e-4, alpha=0.99, eps=1e-5, max_grad_norm=0.5)
    net = SharedParameters.from_config(model.parameters(), cfg)
    assert isinstance(net.optimizer.param_groups[0]["lr"], torch.Tensor)
    ref_opt = torch.optim.RMSprop(reference.parameters(), lr=7e-4, alpha=0.99, eps=1e-5)
    for step in range(4):
        lr = annealed_lr(7e-4, step, 4)
        set_lr(net.optimizer, lr)
        set_lr(ref_opt, lr)
        x = torch.randn(5, 6)
        net.apply(model(x).pow(2).sum())
        reference(x).pow(2).sum().backward()
        torch.nn.utils.clip_grad_norm_(reference.parameters(), 0.5)
        ref_opt.step()
        ref_opt.zero_grad()
    assert float(net.optimizer.param_groups[0]["lr"]) == pytest.approx(7e-4 / 4)
    for p, q in zip(model.parameters(), reference.parameters(), strict=True):
        torch.testing.assert_close(p, q)
