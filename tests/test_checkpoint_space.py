"""A full disk while a checkpoint is written: a plain message, the previous checkpoint kept."""

from __future__ import annotations

import errno
import shutil
from collections import namedtuple

import pytest
import torch

from torchrl_saev.artefacts.checkpoint import load_checkpoint, save_checkpoint

# the message torch's zip writer gives when the disk fills up under it
TORCH_FULL = "[enforce fail at inline_container.cc:672] . unexpected pos 4160 vs 4054"
Usage = namedtuple("Usage", "total used free")


def _previous(tmp_path):
    path = tmp_path / "checkpoints" / "last.pt"
    save_checkpoint({"step": 800, "w": torch.ones(3)}, path)
    return path


def _assert_kept(path):
    state = load_checkpoint(path)
    assert state["step"] == 800 and state["w"].equal(torch.ones(3))
    assert [p.name for p in path.parent.iterdir()] == ["last.pt"]  # no temp file left


def _failing_save(error: BaseException):
    def save(obj, f, *args, **kwargs):
        f.write(b"PK\x03\x04 partial")
        raise error

    return save


@pytest.mark.parametrize(
    "error",
    [RuntimeError(TORCH_FULL), OSError(errno.ENOSPC, "No space left on device")],
    ids=["torch-zip-writer", "enospc"],
)
def test_a_full_disk_is_named_and_the_previous_checkpoint_survives(tmp_path, monkeypatch, error):
    path = _previous(tmp_path)
    monkeypatch.setattr(torch, "save", _failing_save(error))
    monkeypatch.setattr(shutil, "disk_usage", lambda p: Usage(10**9, 10**9, 0))
    with pytest.raises(OSError) as info:
        save_checkpoint({"step": 1600, "w": torch.zeros(3)}, path)
    assert info.value.errno == errno.ENOSPC
    message = str(info.value)
    assert "no space left on /" in message and message.endswith(f" while writing {path}")
    _assert_kept(path)


def test_a_write_error_with_space_left_is_not_called_a_full_disk(tmp_path, monkeypatch):
    path = _previous(tmp_path)
    monkeypatch.setattr(torch, "save", _failing_save(RuntimeError("some other failure")))
    monkeypatch.setattr(shutil, "disk_usage", lambda p: Usage(10**9, 0, 10**9))
    with pytest.raises(RuntimeError, match="some other failure"):
        save_checkpoint({"step": 1600}, path)
    _assert_kept(path)
