"""A network file carries the digest of its own content and is checked wherever it sits: a
published network copied out of its folder with a byte flipped, truncated, or with an
edited tensor is refused in one line naming it, before any work; a good file round-trips."""

from __future__ import annotations

import doctest
import hashlib
import importlib.util
import os
import re
import shutil
import struct
import subprocess
import sys
import warnings
import zipfile
from pathlib import Path

import pytest
import torch

from torchrl_saev.artefacts import checkpoint_digest
from torchrl_saev.artefacts.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from torchrl_saev.artefacts.checkpoint_digest import (
    DIGEST_KEY,
    content_digest,
    read_verified,
    save_with_digest,
)
from torchrl_saev.cli.checkpoint_network import load_checkpoint_network
from torchrl_saev.envs.games import resolve_game
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.pretraining import published
from torchrl_saev.pretraining.cache import given_checkpoint_problem
from torchrl_saev.return_space import ReturnSpace

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "docs" / "results" / "pretrained"
NAME = "Pong_sl_v_s0"
PONG = resolve_game("Pong")
LEARNER = ReturnSpace(gamma=0.99, transformed=True, clip_rewards=False)


def test_the_digest_is_the_sha256_of_the_documented_encoding():
    state = {
        "update": 3,
        "network": {"b": torch.tensor([True]), "w": torch.tensor([[1.0], [-2.0]])},
        "pretrain": {"value_trained": True, "label": None, "betas": (0.9, 0.5)},
        DIGEST_KEY: "not hashed",
    }
    encoded = b"".join(
        [
            b"dict 3\n",
            b"'network'\ndict 2\n",
            b"'b'\ntensor torch.bool (1,)\n\x01",
            b"'w'\ntensor torch.float32 (2, 1)\n" + struct.pack("<2f", 1.0, -2.0),
            b"'pretrain'\ndict 3\n",
            b"'betas'\ntuple 2\n0.9\n0.5\n",
            b"'label'\nnull\n",
            b"'value_trained'\ntrue\n",
            b"'update'\n3\n",
        ]
    )
    assert content_digest(state) == hashlib.sha256(encoded).hexdigest()
    # a one-bit flip of the pickled True (0x88 -> 0x89) is a changed content too
    flipped = {**state, "pretrain": {**state["pretrain"], "value_trained": False}}
    assert content_digest(flipped) != content_digest(state)
    examples = doctest.testmod(checkpoint_digest)
    assert (examples.attempted, examples.failed) == (4, 0)


def test_a_good_file_round_trips(tmp_path):
    torch.manual_seed(0)
    network = make_a3c_modules(6, 88, 4).network.state_dict()
    state = {"network": network, "game": PONG, "input_size": 88, "pretrain": {"name": "sl"}}
    digest = save_with_digest(state, tmp_path / "a.pt")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a file with its digest is read without a warning
        loaded = read_verified(tmp_path / "a.pt")
    assert loaded[DIGEST_KEY] == digest == content_digest(state) == content_digest(loaded)
    assert loaded["network"].keys() == network.keys()
    for name, tensor in network.items():
        assert torch.equal(loaded["network"][name], tensor), name
    # the digest is of the content, not of the file: saved with its entries in another
    # order, the bytes differ and the digest holds
    save_checkpoint(dict(reversed(loaded.items())), tmp_path / "b.pt")
    assert (tmp_path / "a.pt").read_bytes() != (tmp_path / "b.pt").read_bytes()
    assert read_verified(tmp_path / "b.pt")[DIGEST_KEY] == digest


def test_a_file_without_a_digest_is_read_with_a_warning_naming_it(tmp_path):
    path = save_checkpoint({"network": {"w": torch.zeros(1)}, "game": PONG}, tmp_path / "own.pt")
    with pytest.warns(UserWarning, match=rf"^{path} records no digest of its content"):
        assert read_verified(path)["game"] == PONG
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_verified(path, vouched=True)  # its manifest's sha256 matched
        training = save_checkpoint({"network": {}, "step": 100}, tmp_path / "last.pt")
        read_verified(training)


def test_every_published_network_carries_its_digest():
    entries = published.read_manifest(FOLDER)
    assert len(entries) == 10
    for name, entry in entries.items():
        file = FOLDER / entry["file"]
        assert published.digest_problem(file) is None, name
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            state = read_verified(file)
        assert state[DIGEST_KEY] == entry["content_sha256"], name
        # the sha256 that the runs started from the file before the digest record
        assert len(entry["sha256_before_digest"]) == 64 != entry["sha256"], name


def tensor_data_offset(path: Path) -> int:
    """The middle of the largest tensor's bytes in the torch zip at ``path``."""
    with zipfile.ZipFile(path) as archive:
        largest = max(archive.infolist(), key=lambda info: info.file_size)
    with open(path, "rb") as f:
        f.seek(largest.header_offset)
        header = f.read(30)  # a zip local file header: its name and extra field follow
    name_length, extra_length = struct.unpack("<HH", header[26:30])
    return largest.header_offset + 30 + name_length + extra_length + largest.file_size // 2


def flip_a_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[tensor_data_offset(path)] ^= 0x01
    path.write_bytes(data)


def truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def edit_a_tensor(path: Path) -> None:
    state = load_checkpoint(path)
    state["network"]["fc2.bias"][0] += 1e-3
    save_checkpoint(state, path)  # the digest it records is the old content's


RECORDED = published.read_manifest(FOLDER)[NAME]["content_sha256"]
CHANGED = (
    rf"records the content sha256 {RECORDED[:16]}\.\.\., its content hashes to "
    r"[0-9a-f]{16}\.\.\. \(a changed or torn copy: fetch or make the file again\)"
)
UNREADABLE = (
    r"RuntimeError: PytorchStreamReader failed reading zip archive: failed finding central "
    r"directory\. This is an internal miniz error\. .*"
)
TORN = {
    # case: (damage, the problem a run's check finds, play's and inspect's error)
    "flipped byte": (flip_a_byte, CHANGED, "{file} " + CHANGED),
    "truncated": (
        truncate,
        rf"cannot be read as a checkpoint \({UNREADABLE}\)",
        "checkpoint {file} cannot be read: " + UNREADABLE,
    ),
    "edited tensor": (edit_a_tensor, CHANGED, "{file} " + CHANGED),
}


@pytest.fixture
def published_copy(tmp_path) -> Path:
    """The published ``Pong_sl_v_s0`` copied out of its folder (no manifest beside it)."""
    target = tmp_path / "elsewhere" / "copy.pt"
    target.parent.mkdir()
    shutil.copyfile(FOLDER / f"{NAME}.pt", target)
    return target


def test_a_copy_loads_as_the_published_network(published_copy):
    assert given_checkpoint_problem(published_copy, PONG, 88, 4, LEARNER) is None
    assert load_checkpoint_network(published_copy).game == PONG


@pytest.mark.parametrize("case", list(TORN))
def test_a_torn_copy_outside_the_folder_is_refused_naming_it(case, published_copy):
    damage, problem, error = TORN[case]
    damage(published_copy)
    found = given_checkpoint_problem(published_copy, PONG, 88, 4, LEARNER)
    assert re.fullmatch(problem, found), found
    with pytest.raises(CheckpointError) as raised:
        load_checkpoint_network(published_copy)
    expected = error.replace("{file}", re.escape(str(published_copy)))
    assert re.fullmatch(expected, str(raised.value)), raised.value


def test_a_training_start_from_a_flipped_copy_is_one_line_and_writes_nothing(
    published_copy, tmp_path
):
    flip_a_byte(published_copy)
    run = tmp_path / "run"
    env = {**os.environ, "TORCHRL_SAEV_CACHE": str(tmp_path / "cache")}
    env.pop("HYDRA_FULL_ERROR", None)
    given = f"pretrain.checkpoint={published_copy}"
    proc = subprocess.run(
        [sys.executable, "-m", "torchrl_saev.train", "+exp=smoke", "pretrain=sl_v", given]
        + [f"hydra.run.dir={run}"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr[-3000:]
    (line,) = [line for line in proc.stderr.splitlines() if "train: error:" in line]
    assert re.fullmatch(rf"train: error: {re.escape(given)} {CHANGED}", line), line
    assert "Traceback" not in proc.stderr
    # Hydra makes the run directory before the library's code runs; the run writes nothing
    assert not (run / "provenance.yaml").exists() and not (run / "checkpoints").exists()
    assert not (tmp_path / "cache").exists()
    assert list(tmp_path.rglob("*.pt")) == [published_copy]


def load_tool():
    tool = ROOT / "tools" / "add_content_digest.py"
    spec = importlib.util.spec_from_file_location("add_content_digest", tool)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_tool_adds_the_digest_and_keeps_the_old_sha256(tmp_path, capsys):
    tool = load_tool()
    network = {"fc2.bias": torch.tensor([0.25, -1.5]), "fc3.weight": torch.ones(1, 2)}
    state = {"network": network, "game": PONG, "update": 50}
    file = save_checkpoint(state, tmp_path / "N.pt")
    old = published.sha256_file(file)
    published.update_entry(tmp_path, "N", {"file": "N.pt", "sha256": old})
    assert tool.main([str(tmp_path)]) == 0
    entry = published.read_manifest(tmp_path)["N"]
    assert entry["sha256_before_digest"] == old != entry["sha256"]
    assert entry["sha256"] == published.sha256_file(file)
    assert entry["size_bytes"] == file.stat().st_size
    rewritten = read_verified(file)
    assert entry[DIGEST_KEY] == rewritten[DIGEST_KEY] == content_digest(state)
    assert torch.equal(rewritten["network"]["fc2.bias"], torch.tensor([0.25, -1.5]))
    # run again: nothing to do
    assert tool.main([str(tmp_path)]) == 0
    assert published.read_manifest(tmp_path)["N"] == entry
    assert capsys.readouterr().out.splitlines()[-1] == "N: carries a digest already, left as it is"
    # a file that is not the one its manifest lists stops it before any file is written
    published.update_entry(tmp_path, "N", {"sha256": old})
    before = file.read_bytes()
    assert tool.main([str(tmp_path)]) == 1
    assert file.read_bytes() == before
    assert capsys.readouterr().err.startswith(f"{file} has sha256 {entry['sha256'][:16]}...")
