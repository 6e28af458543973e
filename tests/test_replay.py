"""The SIL replay memory D: rebuilt stacks, FIFO eviction, returns, priorities, persistence."""

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from torchrl_saev.artefacts.checkpoint import CheckpointError
from torchrl_saev.envs.frames import resize_to_input
from torchrl_saev.functional import paper_value_transform
from torchrl_saev.replay import SILMemory, stack_offsets
from torchrl_saev.replay.frame_storage import FRAME_KEY
from torchrl_saev.return_space import ReturnSpace

torch.set_num_threads(1)

SIDE = 6


def _frames(values) -> torch.Tensor:
    """One constant ``SIDE x SIDE`` frame per value, so a stack is read off its corners."""
    values = torch.as_tensor(values, dtype=torch.uint8)
    return values.view(-1, 1, 1).expand(-1, SIDE, SIDE).contiguous()


def _env_stacks(frames: torch.Tensor, terminated: torch.Tensor, depth: int = 4) -> torch.Tensor:
    """Stacks the way the environment builds them: reset fill, then a sliding window."""
    stacks, window = [], None
    for t, frame in enumerate(frames):
        if window is None or bool(terminated[t - 1]):
            window = [frame] * depth
        else:
            window = window[1:] + [frame]
        stacks.append(torch.stack(window))
    return torch.stack(stacks)


def _episode(values, terminated=None, rewards=None, stacked=False) -> TensorDict:
    frames = _frames(values)
    length = frames.shape[0]
    if terminated is None:
        terminated = torch.arange(length) == length - 1
    terminated = torch.as_tensor(terminated, dtype=torch.bool)
    rewards = torch.zeros(length) if rewards is None else torch.as_tensor(rewards).float()
    pixels = _env_stacks(frames, terminated) if stacked else frames
    return TensorDict(
        pixels=pixels,
        action=torch.arange(length) % 3,
        reward=rewards.view(length, 1),
        terminated=terminated.view(length, 1),
        batch_size=[length],
    )


def _corner(pixels: torch.Tensor) -> torch.Tensor:
    return pixels[..., 0, 0]


def test_stack_offsets_cap_at_frame_stack():
    start = torch.tensor([True, False, False, False, False, True, False])
    assert stack_offsets(start, 4).tolist() == [0, 1, 2, 3, 3, 0, 1]
    with pytest.raises(ValueError, match="True at step 0"):
        stack_offsets(torch.tensor([False, True]), 4)


@pytest.mark.parametrize("stacked", [False, True])
def test_rebuilt_stacks_equal_env_stacks(stacked):
    values = torch.arange(1, 24)
    terminated = torch.zeros(23, dtype=torch.bool)
    terminated[[6, 8, 22]] = True  # life segments of 7, 2 and 14 steps
    memory = SILMemory(100, generator=torch.Generator().manual_seed(0))
    index = memory.add_episode(_episode(values, terminated, stacked=stacked))
    expected = _env_stacks(_frames(values), terminated)
    assert index.tolist() == list(range(23))
    assert torch.equal(memory.storage.get(index)["pixels"], expected)
    batch = memory.sample(64)
    assert batch["pixels"].shape == (64, 4, SIDE, SIDE)
    assert batch["pixels"].dtype == torch.uint8
    assert torch.equal(batch["pixels"], expected[batch["index"]])
    assert torch.equal(batch["action"], batch["index"] % 3)


def test_no_stack_crosses_an_episode_start():
    memory = SILMemory(50)
    memory.add_episode(_episode([1, 2, 3, 4, 5]))
    memory.add_episode(_episode([11, 12, 13]))
    stacks = _corner(memory.storage.get(torch.arange(8))["pixels"])
    assert stacks[5].tolist() == [11, 11, 11, 11]
    assert stacks[6].tolist() == [11, 11, 11, 12]
    assert stacks[7].tolist() == [11, 11, 12, 13]
    assert stacks[4].tolist() == [2, 3, 4, 5]


def test_stacks_from_env_restart_where_the_env_restarts():
    # a stack that neither slides on nor is a reset fill cannot be rebuilt
    episode = _episode([1, 2, 3, 4], stacked=True)
    episode["pixels"][2] = _frames([9, 8, 7, 6])
    with pytest.raises(ValueError, match="step 2"):
        SILMemory(10).add_episode(episode)


def test_stacks_equal_the_real_env_stacks_over_pong_steps():
    from torchrl_saev.envs import make_atari_env

    env = make_atari_env("Pong", seed=0)
    torch.manual_seed(0)
    rollout = env.rollout(50, break_when_any_done=False)
    env.close()
    memory = SILMemory(100)
    index = memory.add_episode(rollout)
    assert len(memory) == 50
    assert memory.frame_shape == (88, 88)
    assert torch.equal(memory.storage.get(index)["pixels"], rollout["pixels"])


def _reference_stack(values, starts, survivors_from, g, depth=4):
    """Stack of global step ``g`` when steps before ``survivors_from`` were evicted."""
    first = max(starts[g], survivors_from)
    return [values[max(g - k, first)] for k in range(depth - 1, -1, -1)]


def test_fifo_keeps_the_newest_and_survivor_stacks_never_read_evicted_frames():
    memory = SILMemory(10)
    episodes = [[1, 2, 3, 4, 5, 6], [11, 12, 13, 14, 15, 16, 17], [21, 22, 23, 24]]
    values, starts = [], []
    for episode in episodes:
        starts += [len(values)] * len(episode)
        values += episode
        memory.add_episode(_episode(episode))
        survivors_from = max(0, len(values) - 10)
        slots = [g % 10 for g in range(survivors_from, len(values))]
        stacks = _corner(memory.storage.get(torch.tensor(slots))["pixels"]).tolist()
        expected = [
            _reference_stack(values, starts, survivors_from, g)
            for g in range(survivors_from, len(values))
        ]
        assert stacks == expected
    assert len(memory) == 10
    kept = sorted(_corner(memory.storage._storage[FRAME_KEY]).tolist())
    assert kept == [12, 13, 14, 15, 16, 17, 21, 22, 23, 24]
    slot_of = {v: g % 10 for g, v in enumerate(values)}
    read = lambda v: _corner(memory.storage.get(slot_of[v])["pixels"]).tolist()  # noqa: E731
    assert read(12) == [12, 12, 12, 12]  # 11 was overwritten: clamped to the oldest survivor
    assert read(14) == [12, 12, 13, 14]
    assert read(15) == [12, 13, 14, 15]  # reads slots 7, 8, 9 then 0: across the ring's end
    assert read(24) == [21, 22, 23, 24]
    assert slot_of[15] == 0 and slot_of[14] == 9


def test_an_episode_longer_than_the_memory_keeps_its_end():
    memory = SILMemory(5)
    memory.add_episode(_episode(list(range(1, 9))))
    assert sorted(_corner(memory.storage._storage[FRAME_KEY]).tolist()) == [4, 5, 6, 7, 8]
    assert _corner(memory.storage.get(0)["pixels"]).tolist() == [4, 4, 4, 4]
    assert _corner(memory.storage.get(2)["pixels"]).tolist() == [4, 4, 5, 6]
    assert _corner(memory.storage.get(4)["pixels"]).tolist() == [5, 6, 7, 8]


def _returns(memory: SILMemory, index: torch.Tensor) -> list[float]:
    return memory.storage.get(index)["return"].view(-1).tolist()


def test_plain_returns_restart_at_every_terminal():
    memory = SILMemory(10, gamma=0.5)
    index = memory.add_episode(
        _episode([1, 2, 3, 4], terminated=[False, True, False, True], rewards=[1, 1, 3, 4])
    )
    assert _returns(memory, index) == pytest.approx([1.5, 1.0, 5.0, 4.0])


def test_transformed_returns_follow_the_recursive_h():
    memory = SILMemory(10, gamma=0.5, value_transform=paper_value_transform())
    index = memory.add_episode(_episode([1, 2, 3], rewards=[1, 0, 2]))

    def h(z):
        return math.copysign(math.sqrt(abs(z) + 1) - 1, z) + 0.01 * z

    # G2 = h(2), G1 = h(0 + 0.5 * 2), G0 = h(1 + 0.5 * 1): h^-1 undoes h exactly
    assert _returns(memory, index) == pytest.approx([h(1.5), h(1.0), h(2.0)], abs=1e-6)
    assert h(2.0) == pytest.approx(0.7520508, abs=1e-7)


def test_rollout_style_keys_under_next_are_read():
    episode = _episode([1, 2, 3], rewards=[0, 0, 1])
    rollout = episode.exclude("reward", "terminated")
    rollout.set(("next", "reward"), episode["reward"])
    rollout.set(("next", "terminated"), episode["terminated"])
    memory = SILMemory(10, gamma=0.5)
    assert _returns(memory, memory.add_episode(rollout)) == pytest.approx([0.25, 0.5, 1.0])
    with pytest.raises(KeyError, match="'reward'"):
        memory.add_episode(episode.exclude("reward"))


def test_bad_pixels_are_rejected_with_the_key_named():
    memory = SILMemory(10)
    episode = _episode([1, 2])
    with pytest.raises(TypeError, match="'pixels' must be uint8"):
        memory.add_episode(episode.set("pixels", episode["pixels"].float()))
    with pytest.raises(ValueError, match="got shape"):
        memory.add_episode(_episode([1, 2]).set("pixels", torch.zeros(2, 3, dtype=torch.uint8)))
    memory.add_episode(_episode([1, 2]))
    with pytest.raises(ValueError, match=r"frames are \(3, 3\)"):
        memory.add_episode(_episode([1, 2]).set("pixels", torch.zeros(2, 3, 3, dtype=torch.uint8)))


def test_demonstrations_are_resized_marked_and_split_at_episodes():
    frames84 = torch.randint(256, (7, 84, 84), dtype=torch.uint8)
    demos = TensorDict(
        pixels=frames84,
        action=torch.arange(7),
        reward=torch.tensor([0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 1.0]),
        terminated=torch.tensor([False, True, False, False, False, False, True]),
        episode=torch.tensor([0, 0, 0, 0, 1, 1, 1]),
        batch_size=[7],
    )
    memory = SILMemory(20, gamma=0.5)
    memory.add_episode(
        _episode(list(range(5)), stacked=False).set(
            "pixels", torch.zeros(5, 88, 88, dtype=torch.uint8)
        )
    )
    assert memory.add_demonstrations(demos, input_size=88) == 7
    data = memory.storage.get(torch.arange(5, 12))
    resized = torch.from_numpy(resize_to_input(frames84.numpy(), 88))
    assert torch.equal(data["pixels"][:, -1], resized)
    assert data["is_demo"].all() and not memory.storage.get(torch.arange(5))["is_demo"].any()
    assert memory.demo_fraction == pytest.approx(7 / 12)
    # episode 0 is cut off after row 3 (no terminal): its return stops there
    assert data["return"].view(-1).tolist() == pytest.approx([0.5, 1.0, 0.0, 0.0, 2.25, 0.5, 1.0])
    # stacks restart after the terminal at row 1 and where episode 1 begins (row 4)
    assert torch.equal(data["pixels"][2], resized[2].expand(4, 88, 88))
    assert torch.equal(data["pixels"][5], torch.stack([resized[4]] * 3 + [resized[5]]))


def _prioritized(capacity: int, seed: int = 0) -> SILMemory:
    return SILMemory(capacity, prioritized=True, generator=torch.Generator().manual_seed(seed))


def test_prioritized_sampling_prefers_high_priorities():
    memory = _prioritized(100)
    memory.add_episode(_episode(list(range(100))))
    high = torch.arange(10)
    memory.update_priority(torch.arange(100), (torch.arange(100) < 10).float() * 7 + 1)
    counts = torch.zeros(100)
    for _ in range(20):
        batch = memory.sample(1000)
        counts += torch.bincount(batch["index"], minlength=100)
    # P(high) = 10 * 8^0.6 / (10 * 8^0.6 + 90) = 0.279 (uniform would give 0.1)
    share = counts[high].sum().item() / counts.sum().item()
    assert 0.25 < share < 0.31
    weight = batch["priority_weight"]
    is_high = batch["index"] < 10
    assert weight[is_high] == pytest.approx(torch.full((int(is_high.sum()),), 8.0**-0.24), rel=1e-4)
    assert weight[~is_high] == pytest.approx(torch.ones(int((~is_high).sum())), rel=1e-4)


def test_new_transitions_enter_with_the_max_priority_and_zero_keeps_a_chance():
    memory = _prioritized(20)
    memory.add_episode(_episode(list(range(10))))
    memory.update_priority(torch.arange(10), torch.tensor([0.0] * 9 + [5.0]))
    index = memory.add_episode(_episode(list(range(10, 12))))
    tree = memory._buffer.sampler._sum_tree
    assert tree[int(index[0])] == pytest.approx(5.0**0.6, rel=1e-5)
    assert tree[0] == pytest.approx((1e-6) ** 0.6, rel=1e-4)


def test_stale_priority_updates_skip_overwritten_slots():
    memory = _prioritized(4)
    memory.add_episode(_episode([1, 2, 3, 4]))
    batch = memory.sample(8)
    memory.add_episode(_episode([5, 6]))  # overwrites slots 0 and 1
    memory.update_priority(
        batch["index"], torch.full((8,), 0.5), generation=batch["index_generation"]
    )
    tree = memory._buffer.sampler._sum_tree
    for slot in batch["index"].tolist():
        expected = 1.0 if slot < 2 else (0.5 + 1e-6) ** 0.6
        assert tree[slot] == pytest.approx(expected, rel=1e-5)
    with pytest.raises(RuntimeError, match="prioritized=True"):
        SILMemory(4).update_priority(torch.tensor([0]), torch.tensor([1.0]))


@pytest.mark.parametrize("prioritized", [False, True])
def test_save_load_round_trip(tmp_path, prioritized):
    def make(seed):
        generator = torch.Generator().manual_seed(seed)
        return SILMemory(16, prioritized=prioritized, gamma=0.9, generator=generator)

    memory = make(1)
    memory.add_episode(_episode(list(range(1, 12)), rewards=torch.arange(11)))
    memory.add_episode(_episode(list(range(20, 29)), terminated=[False] * 9), is_demo=True)
    if prioritized:
        batch = memory.sample(8)
        memory.update_priority(batch["index"], batch["return"].view(-1) / 10)
    path = memory.save(tmp_path / "memory.pt")
    restored = make(2)
    restored.load(path)
    memory._buffer.set_rng(torch.Generator().manual_seed(3))
    restored._buffer.set_rng(torch.Generator().manual_seed(3))
    assert len(restored) == 16 and restored.demo_fraction == pytest.approx(9 / 16)
    for _ in range(2):
        expected, got = memory.sample(32), restored.sample(32)
        assert (got == expected).all()
        # the write position is restored: the next episode lands on the same slots
        new = _episode([40, 41, 42])
        assert torch.equal(memory.add_episode(new.clone()), restored.add_episode(new.clone()))
    if prioritized:
        trees = [m._buffer.sampler._sum_tree[torch.arange(16)] for m in (memory, restored)]
        assert torch.equal(torch.as_tensor(trees[0]), torch.as_tensor(trees[1]))


def test_load_rejects_other_configurations_and_torn_files(tmp_path):
    memory = SILMemory(8)
    memory.add_episode(_episode([1, 2, 3]))
    path = memory.save(tmp_path / "memory.pt")
    with pytest.raises(ValueError, match="capacity=8"):
        SILMemory(9).load(path)
    (tmp_path / "torn.pt").write_bytes(path.read_bytes()[:100])
    with pytest.raises(CheckpointError, match="cannot be read"):
        SILMemory(8).load(tmp_path / "torn.pt")


def test_bytes_per_transition_at_capacity():
    memory = SILMemory(1000)
    memory.add_episode(_episode([1, 2, 3]).set("pixels", torch.zeros(3, 88, 88, dtype=torch.uint8)))
    stored = memory.storage._storage
    nbytes = sum(t.nbytes for t in stored.values(include_nested=True, leaves_only=True))
    assert stored.shape == (1000,)
    assert nbytes / 1000 <= 1.15 * 88 * 88
    assert nbytes / 1000 == 88 * 88 + 1 + 8 + 4 + 1  # frame, offset, action, G, is_demo


def test_sampling_while_adding_from_another_thread():
    import threading

    memory = SILMemory(64)
    memory.add_episode(_episode(list(range(10))))
    errors = []

    def learner():
        try:
            for _ in range(200):
                batch = memory.sample(16)
                stacks = _corner(batch["pixels"]).int()
                # every rebuilt stack is non-decreasing (frame values grow within an episode)
                assert bool((stacks.diff(dim=-1) >= 0).all())
        except Exception as err:  # reported to the main thread
            errors.append(err)

    thread = threading.Thread(target=learner)
    thread.start()
    for start in range(20, 220, 10):
        memory.add_episode(_episode(list(range(start, start + 9))))
    thread.join()
    assert not errors
    assert np.isclose(memory.demo_fraction, 0.0)


def test_human_demonstrations_match_the_loaders_stacks_and_returns(demo_root, tmp_path):
    from torchrl_saev.data import AtariHumanDemos

    demos = AtariHumanDemos("MsPacman", root=demo_root, episodes=[1], cache_dir=tmp_path)
    transform = paper_value_transform()
    memory = SILMemory(5000, value_transform=transform)
    decisions = demos.data["mask"].nonzero()[:, 0]
    assert memory.add_demonstrations(demos.data, input_size=88) == len(decisions) < len(demos)
    stored = memory.storage.get(torch.arange(len(decisions)))
    assert torch.equal(stored["pixels"], demos.frame_stacks(decisions, input_size=88))
    expected = demos.returns(ReturnSpace(gamma=0.99))[decisions]
    assert torch.allclose(stored["return"], expected, atol=1e-5)
    assert torch.equal(stored["action"], demos.data["action"][decisions])
    assert memory.demo_fraction == 1.0
