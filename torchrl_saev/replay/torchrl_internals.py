"""The only places where torchrl_saev relies on TorchRL's internals (TorchRL 0.15).

Everything else in :mod:`torchrl_saev.replay` goes through TorchRL's public API
(``ReplayBuffer.extend/sample/update_priority/empty``, ``Storage.get/set``,
``len(storage)``, ``storage.max_size``, ``RoundRobinWriter.generations_of`` and
``state_dict/load_state_dict``). What is left has no public counterpart; each
access below says why. ``tests/test_torchrl_internals.py`` checks every one of
them against the installed TorchRL and names the attribute and the version
when one is renamed or removed.
"""

from __future__ import annotations

from typing import Any

import torch
import torchrl
from torchrl.data import PrioritizedSampler
from torchrl.data.replay_buffers.storages import Storage

#: keys of ``PrioritizedSampler.state_dict()`` read and written here.
SUM_TREE_KEY, MIN_TREE_KEY, MAX_PRIORITY_KEY = "_sum_tree", "_min_tree", "_max_priority"


def _changed(what: str, err: Exception) -> RuntimeError:
    return RuntimeError(
        f"TorchRL {torchrl.__version__} no longer provides {what} ({err!r}), which "
        "torchrl_saev/replay/torchrl_internals.py relies on (written for TorchRL 0.15)"
    )


def last_write_index(storage: Storage) -> int | None:
    """Slot of the newest transition written to ``storage``, ``None`` before any write."""
    # Storage._last_cursor_index: TorchRL records the last written slot in Storage.set
    # (for its slice samplers and checkpointers) but has no public getter for it. The
    # writer's next slot would do as well, but RoundRobinWriter keeps it in the private
    # _cursor (its state_dict's "_cursor" key) and the storage does not know its writer.
    try:
        return storage._last_cursor_index
    except AttributeError as err:
        raise _changed("Storage._last_cursor_index", err) from err


def set_last_write_index(storage: Storage, index: int) -> None:
    """Makes ``index`` the slot of the newest transition of ``storage``."""
    # Storage._set_last_cursor: a saved memory is restored by extending an empty buffer
    # from slot 0, which leaves the newest write at slot n - 1; a ring that had wrapped
    # must get its saved newest slot back. Storage.load_state_dict does not carry it
    # and writing the rows in ring order instead would copy the whole memory.
    try:
        storage._set_last_cursor(index)
    except AttributeError as err:
        raise _changed("Storage._set_last_cursor", err) from err


def _sampler_state(sampler: PrioritizedSampler) -> dict[str, Any]:
    # PrioritizedSampler.state_dict() is public, but its keys are the sampler's private
    # attribute names and are not documented: they are only read and written here.
    state = sampler.state_dict()
    missing = [k for k in (SUM_TREE_KEY, MIN_TREE_KEY, MAX_PRIORITY_KEY) if k not in state]
    if missing:
        raise _changed(f"the PrioritizedSampler.state_dict() keys {missing}", KeyError(missing))
    return state


def read_priorities(sampler: PrioritizedSampler, n: int) -> tuple[torch.Tensor, tuple[Any, Any]]:
    """Tree values ``(p + eps) ** alpha`` of slots ``[0, n)`` and the ``(max, index)`` priority.

    The trees cannot be read back through ``update_priority`` (it only writes), and
    recomputing ``p`` from them to write them again would not restore them bit for bit.
    """
    state = _sampler_state(sampler)
    tree = torch.as_tensor(state[SUM_TREE_KEY][torch.arange(n)])
    return tree, tuple(state[MAX_PRIORITY_KEY] or (None, None))


def write_priorities(
    sampler: PrioritizedSampler, tree: torch.Tensor, max_priority: tuple[Any, Any] | None
) -> None:
    """Sets the tree values of slots ``[0, len(tree))`` and the ``(max, index)`` priority.

    ``tree`` holds values read by :func:`read_priorities`; ``max_priority`` ``None``
    means no priority was ever set (new transitions then enter with priority 1).
    """
    state = _sampler_state(sampler)
    index = torch.arange(len(tree))
    state[SUM_TREE_KEY][index] = tree
    state[MIN_TREE_KEY][index] = tree
    state[MAX_PRIORITY_KEY] = max_priority
    sampler.load_state_dict(state)
