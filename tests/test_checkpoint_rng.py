"""A checkpoint's RNG state: every global generator through a saved file, the old form
(torch's CPU generator alone) still restored, another machine's accelerator state left out."""

from __future__ import annotations

import random

import numpy as np
import torch

from torchrl_saev.artefacts.checkpoint import (
    load_checkpoint,
    restore_rng,
    rng_state,
    save_checkpoint,
)


def _draws() -> tuple:
    return random.random(), float(np.random.rand()), float(torch.rand(()))


def test_each_global_generator_continues_where_the_checkpoint_was_taken(tmp_path):
    random.seed(1), np.random.seed(2), torch.manual_seed(3)
    _draws()
    path = tmp_path / "last.pt"
    save_checkpoint({"rng": rng_state()}, path)  # through the file, as weights_only reads it
    expected = _draws()
    random.seed(7), np.random.seed(7), torch.manual_seed(7)
    assert _draws() != expected

    restore_rng(load_checkpoint(path)["rng"])
    assert _draws() == expected


def test_a_checkpoint_from_before_holds_torchs_generator_alone():
    torch.manual_seed(5)
    old_form = torch.get_rng_state()
    expected = float(torch.rand(()))
    torch.manual_seed(6)
    restore_rng(old_form)
    assert float(torch.rand(())) == expected


def test_an_accelerators_state_is_left_out_where_the_machine_has_none(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    saved = rng_state()
    saved["torch_cuda"] = [torch.zeros(16, dtype=torch.uint8)]  # from a GPU machine
    expected = _draws_after(saved)
    assert expected == _draws_after(saved)


def _draws_after(saved: dict) -> tuple:
    restore_rng(saved)  # GlobalRNGState alone raises: CUDA RNG state but CUDA is unavailable
    return _draws()
