"""The TorchRL internals of torchrl_saev/replay/torchrl_internals.py still exist and mean the same.

Each test names the attribute and the installed TorchRL version when it fails, so a
TorchRL upgrade that renames or removes one points at the line of the adapter to fix.
"""

from __future__ import annotations

import pytest
import torch
import torchrl
from tensordict import TensorDict
from torchrl.data import (
    LazyTensorStorage,
    PrioritizedSampler,
    RoundRobinWriter,
    Storage,
    TensorDictReplayBuffer,
)

from torchrl_saev.replay import torchrl_internals as internals


def _changed(attribute: str, detail: str) -> str:
    return (
        f"TorchRL {torchrl.__version__}: {attribute} {detail}; update "
        "torchrl_saev/replay/torchrl_internals.py (written for TorchRL 0.15)"
    )


def _buffer(capacity: int, *, prioritized: bool = False) -> TensorDictReplayBuffer:
    sampler = PrioritizedSampler(capacity, alpha=0.6, beta=0.4, eps=1e-6) if prioritized else None
    kwargs = {"sampler": sampler} if prioritized else {}
    return TensorDictReplayBuffer(
        storage=LazyTensorStorage(capacity), writer=RoundRobinWriter(), **kwargs
    )


def _rows(n: int, start: int = 0) -> TensorDict:
    return TensorDict(x=torch.arange(start, start + n), batch_size=[n])


def test_storage_last_cursor_index_is_the_newest_written_slot():
    name = "Storage._last_cursor_index"
    assert isinstance(getattr(Storage, "_last_cursor_index", None), property), _changed(
        name, "is no longer a property of torchrl.data.Storage"
    )
    rb = _buffer(5)
    assert internals.last_write_index(rb.storage) is None, _changed(name, "is not None when empty")
    newest = []
    for n in (3, 4, 2):  # the second and third writes wrap around the ring
        index = rb.extend(_rows(n))
        newest.append(internals.last_write_index(rb.storage))
        assert newest[-1] == int(index[-1]), _changed(name, "is no longer the last written slot")
    assert newest == [2, 1, 3]


def test_storage_set_last_cursor_sets_the_newest_slot():
    name = "Storage._set_last_cursor"
    assert callable(getattr(Storage, "_set_last_cursor", None)), _changed(
        name, "is no longer a method of torchrl.data.Storage"
    )
    rb = _buffer(5)
    rb.extend(_rows(5))
    internals.set_last_write_index(rb.storage, 1)
    assert internals.last_write_index(rb.storage) == 1, _changed(
        name, "no longer sets what Storage._last_cursor_index reads"
    )


def test_prioritized_sampler_state_dict_keys_hold_the_trees_and_the_max_priority():
    rb = _buffer(8, prioritized=True)
    rb.extend(_rows(6), update_priority=False)
    state = rb.sampler.state_dict()
    for key in (internals.SUM_TREE_KEY, internals.MIN_TREE_KEY, internals.MAX_PRIORITY_KEY):
        assert key in state, _changed(
            f"PrioritizedSampler.state_dict()[{key!r}]", f"is missing (keys: {sorted(state)})"
        )
    rb.update_priority(torch.arange(6), torch.tensor([0.0, 1.0, 2.0, 3.0, 4.0, 0.5]))
    tree, (max_priority, max_index) = internals.read_priorities(rb.sampler, 6)
    expected = (torch.tensor([0.0, 1.0, 2.0, 3.0, 4.0, 0.5]) + 1e-6) ** 0.6
    assert torch.allclose(tree, expected), _changed(
        f"PrioritizedSampler.state_dict()[{internals.SUM_TREE_KEY!r}]",
        "no longer holds (p + eps) ** alpha per slot",
    )
    assert (float(max_priority), int(max_index)) == pytest.approx((4.0, 4)), _changed(
        f"PrioritizedSampler.state_dict()[{internals.MAX_PRIORITY_KEY!r}]",
        "is no longer the raw (max priority, its slot)",
    )


def test_written_priorities_drive_sampling_and_new_transitions():
    rb = _buffer(8, prioritized=True)
    rb.extend(_rows(4), update_priority=False)
    tree = torch.tensor([0.0, 0.0, 3.0, 0.0]) + 1e-9
    internals.write_priorities(rb.sampler, tree, (torch.tensor(7.0), torch.tensor(2)))
    key = f"PrioritizedSampler.load_state_dict()[{internals.SUM_TREE_KEY!r}]"
    assert torch.equal(internals.read_priorities(rb.sampler, 4)[0], tree), _changed(
        key, "does not restore the trees as given"
    )
    sample = rb.sample(16)
    assert (sample["index"] == 2).all(), _changed(key, "does not drive sampling")
    rb.extend(_rows(1, start=4))  # enters with the restored max priority
    added = internals.read_priorities(rb.sampler, 5)[0][4]
    assert added == pytest.approx((7.0 + 1e-6) ** 0.6), _changed(
        f"PrioritizedSampler.load_state_dict()[{internals.MAX_PRIORITY_KEY!r}]",
        "no longer sets the priority new transitions enter with",
    )
    internals.write_priorities(rb.sampler, tree, None)
    rb.extend(_rows(1, start=5))  # no priority was ever set: 1
    assert internals.read_priorities(rb.sampler, 6)[0][5] == pytest.approx((1.0 + 1e-6) ** 0.6)


def test_a_missing_internal_is_reported_with_its_name_and_the_torchrl_version():
    with pytest.raises(RuntimeError, match=rf"TorchRL {torchrl.__version__} .*_last_cursor_index"):
        internals.last_write_index(object())
    with pytest.raises(RuntimeError, match=r"_set_last_cursor"):
        internals.set_last_write_index(object(), 0)

    class Sampler:
        def state_dict(self):
            return {"_sum_tree": None}

    with pytest.raises(RuntimeError, match=r"state_dict\(\) keys \['_min_tree', '_max_priority'\]"):
        internals.read_priorities(Sampler(), 1)
