"""``python -m torchrl_saev.inspect``: Grad-CAM and saliency maps against computations written
out with autograd, the grid, the checkpoints it reads, its errors and the command itself."""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from PIL import Image

from torchrl_saev import inspect as inspect_cli
from torchrl_saev.artefacts.checkpoint import CheckpointError, save_checkpoint
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.cli.checkpoint_network import CheckpointNetwork
from torchrl_saev.data import AtariHumanDemos
from torchrl_saev.envs.games import minimal_action_set
from torchrl_saev.inspect import demo_state_rows, load_network
from torchrl_saev.models import A3CNetwork
from torchrl_saev.reporting.saliency import (
    EXTRA_HINT,
    MAP_TITLES,
    SaliencyError,
    chosen_actions,
    grad_cam,
    gradient_saliency,
    plot_saliency_grid,
    saliency_maps,
)
from torchrl_saev.training.config import EnvConfig

PONG_ACTIONS = len(minimal_action_set("Pong"))


@pytest.fixture(scope="module")
def initialised() -> A3CNetwork:
    torch.manual_seed(0)
    return A3CNetwork(PONG_ACTIONS).eval()


@pytest.fixture
def network(initialised) -> A3CNetwork:
    """A fresh copy of one initialisation (the orthogonal init of fc1 takes a while)."""
    return copy.deepcopy(initialised)


@pytest.fixture
def pixels() -> torch.Tensor:
    generator = torch.Generator().manual_seed(1)
    return torch.randint(0, 256, (2, 4, 88, 88), dtype=torch.uint8, generator=generator)


def conv3_and_outputs(network: A3CNetwork, pixels: torch.Tensor):
    """conv3's output (before its ReLU) and the network's outputs, in one forward pass."""
    seen = {}
    hook = network.trunk.conv3.register_forward_hook(lambda m, i, out: seen.update(out=out))
    try:
        logits, value = network(pixels.float())
    finally:
        hook.remove()
    return seen["out"], logits, value


def grad_cam_written_out(activations: torch.Tensor, target: torch.Tensor) -> np.ndarray:
    """ReLU(sum_k alpha_k A_k), alpha_k the mean over space of d target / d A_k, in NumPy,
    then upsampled bilinearly to 88x88. The states of a batch do not interact, so the
    gradient of the sum is each state's own."""
    (grads,) = torch.autograd.grad(target.sum(), activations)
    a, g = activations.detach().numpy(), grads.numpy()
    alpha = g.mean(axis=(2, 3))
    cam = np.maximum((alpha[:, :, None, None] * a).sum(axis=1), 0.0)
    up = F.interpolate(torch.from_numpy(cam)[:, None], size=(88, 88), mode="bilinear")
    return up[:, 0].numpy()


def test_grad_cam_is_the_written_out_computation_for_the_action_and_the_value(network, pixels):
    actions = chosen_actions(network, pixels)
    activations, logits, value = conv3_and_outputs(network, pixels)
    assert activations.shape == (2, 64, 11, 11)
    expected = grad_cam_written_out(activations, logits[torch.arange(2), actions])
    got = grad_cam(network, pixels, actions)
    assert got.shape == (2, 88, 88) and got.dtype == np.float32
    assert expected.max() > 0  # not a vacuous comparison of zeros
    np.testing.assert_allclose(got, expected, rtol=1e-4, atol=1e-6 * expected.max())

    activations, _, value = conv3_and_outputs(network, pixels)
    expected = grad_cam_written_out(activations, value[:, 0])
    got = grad_cam(network, pixels)
    assert expected.max() > 0
    np.testing.assert_allclose(got, expected, rtol=1e-4, atol=1e-6 * expected.max())


def test_saliency_is_the_absolute_input_gradient_max_over_frames(network, pixels):
    actions = chosen_actions(network, pixels)
    x = pixels.float().requires_grad_()
    logits, _ = network(x)
    (grads,) = torch.autograd.grad(logits[torch.arange(2), actions].sum(), x)
    expected = grads.abs().amax(dim=1).numpy()
    got = gradient_saliency(network, pixels, actions)
    assert got.shape == (2, 88, 88) and expected.max() > 0
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-7 * expected.max())
    assert pixels.dtype == torch.uint8 and not pixels.requires_grad  # the input is left alone


def test_the_chosen_action_is_the_argmax_of_the_logits(network, pixels):
    with torch.no_grad():
        network.fc2.bias.copy_(torch.tensor([0.0, 0.0, 0.0, 50.0, 0.0, 0.0]))
        logits, _ = network(pixels)
    assert logits.argmax(-1).tolist() == [3, 3]
    maps = saliency_maps(network, pixels)
    assert maps.actions.tolist() == [3, 3] and maps.actions.dtype == np.int64
    np.testing.assert_array_equal(chosen_actions(network, pixels), logits.argmax(-1))


def test_saliency_maps_shapes_and_frames(network, pixels):
    maps = saliency_maps(network, pixels)
    np.testing.assert_array_equal(maps.frames, pixels[:, -1].numpy())  # the newest frame
    for saliency_map in maps.maps():
        assert saliency_map.shape == (2, 88, 88) and saliency_map.dtype == np.float32
        assert saliency_map.min() >= 0
    # Grad-CAM on the 84x84 input of another network is upsampled to 84x84
    small = A3CNetwork(PONG_ACTIONS, input_size=84).eval()
    assert saliency_maps(small, pixels[..., :84, :84]).gradcam_value.shape == (2, 84, 84)


def test_the_grid_has_a_row_per_state_and_a_frame_plus_three_maps_per_network(
    network, pixels, tmp_path
):
    maps = saliency_maps(network, pixels)
    fig = plot_saliency_grid([("[SL]", maps), ("[AE]", maps)], ["a", "b"], ["N"] * 6)
    assert len(fig.axes) == 2 * (1 + 2 * len(MAP_TITLES))
    assert [sub.get_suptitle() for sub in fig.subfigs] == ["frame", "[SL]", "[AE]"]
    assert [len(sub.axes) for sub in fig.subfigs] == [2, 6, 6]
    assert [ax.get_title() for ax in fig.subfigs[1].axes[:3]] == list(MAP_TITLES)
    fig.savefig(tmp_path / "grid.png", dpi=100)
    width, height = Image.open(tmp_path / "grid.png").size
    assert (width, height) == tuple(round(v * 100) for v in fig.get_size_inches())


# -- checkpoints ---------------------------------------------------------------------------
def pretrain_state(network: A3CNetwork, game: str = "Pong", label: str = "[SL]") -> dict:
    """The keys of a pre-training checkpoint that inspect reads."""
    return {
        "network": network.state_dict(),
        "update": 20,
        "game": game,
        "num_actions": PONG_ACTIONS,
        "input_size": 88,
        "frame_stack": 4,
        "pretrain": {"name": "sl", "label": label},
    }


def training_state(network: A3CNetwork, pretrain: str = "sl_v_ae") -> dict:
    """The keys of a training checkpoint (``checkpoints/last.pt``) that inspect reads."""
    label = {"none": None, "sl_v_ae": "[SL+V+AE]"}[pretrain]
    return {
        "network": network.state_dict(),
        "step": 1_000_000,
        "config": {
            "game": "PongNoFrameskip-v4",
            "env": {"input_size": 88, "frame_stack": 4},
            "algo": {"name": "a3ctb_sil", "label": "A3CTB+SIL"},
            "pretrain": {"name": pretrain, "label": label},
        },
    }


def test_a_run_directory_gives_its_training_checkpoint_else_its_pre_training_one(network, tmp_path):
    run = RunDir(tmp_path / "run")
    save_checkpoint(pretrain_state(network), run.pretrain_checkpoint)
    loaded = load_network(run.path, "Pong")
    assert loaded.path == run.pretrain_checkpoint and "[SL]" in loaded.label
    save_checkpoint(training_state(network), run.checkpoint)
    loaded = load_network(run.path, "PongNoFrameskip-v4")
    assert loaded.path == run.checkpoint and "step" in loaded.label
    assert not loaded.network.training
    for name, value in network.state_dict().items():
        torch.testing.assert_close(loaded.network.state_dict()[name], value)
    assert load_network(run.path, "Pong", label="after").label == "after"  # --labels


def test_a_checkpoint_of_another_game_is_refused_naming_the_file_and_both_games(
    network, tmp_path, capsys, monkeypatch
):
    path = save_checkpoint(pretrain_state(network, game="MsPacman"), tmp_path / "m.pt")
    with pytest.raises(CheckpointError, match=r"m\.pt is of MsPacman, not of Pong"):
        load_network(path, "Pong")
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    assert inspect_cli.main([str(path), "--game", "Pong"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"inspect: error: checkpoint {path} is of MsPacman, not of Pong"


def test_a_network_that_does_not_fit_the_game_is_refused_naming_the_file(tmp_path):
    nine = A3CNetwork(9)  # MsPacman's actions, stored as Pong
    path = save_checkpoint(pretrain_state(nine), tmp_path / "nine.pt")
    with pytest.raises(
        CheckpointError, match=r"nine\.pt: its policy head has 9 actions, Pong has 6"
    ):
        load_network(path, "Pong")
    state = pretrain_state(nine)
    state["input_size"] = 120  # conv3's 15x15 map does not fit fc1
    path = save_checkpoint(state, tmp_path / "wide.pt")
    with pytest.raises(CheckpointError, match=r"wide\.pt"):
        load_network(path, "Pong")


def test_without_captum_the_command_names_the_extra(network, pixels, tmp_path, capsys, monkeypatch):
    path = save_checkpoint(pretrain_state(network), tmp_path / "sl.pt")
    monkeypatch.setitem(sys.modules, "captum", None)  # import captum raises ImportError
    monkeypatch.setitem(sys.modules, "captum.attr", None)
    with pytest.raises(SaliencyError, match=EXTRA_HINT.replace("[", r"\[").replace("]", r"\]")):
        saliency_maps(network, pixels)
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    assert inspect_cli.main([str(path), "--game", "Pong"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("inspect: error: ") and EXTRA_HINT in line, line


# -- the demonstration states ----------------------------------------------------------------
@pytest.fixture(scope="module")
def pong_demos(demo_root, demo_cache) -> AtariHumanDemos:
    return AtariHumanDemos("Pong", root=demo_root, episodes=[2], cache_dir=demo_cache)


def test_states_are_fixed_spread_over_the_episode_and_read_as_training_reads_them(
    pong_demos, network, monkeypatch
):
    decisions = np.flatnonzero(pong_demos.data["mask"].numpy())
    rows = demo_state_rows(pong_demos, 5)
    assert rows[0] == decisions[0] and rows[-1] == decisions[-1]
    assert np.all(np.diff(rows) > 0) and pong_demos.data["mask"][rows].all()
    gaps = np.diff(np.searchsorted(decisions, rows))
    assert gaps.max() - gaps.min() <= 1  # evenly spaced over the decision states
    np.testing.assert_array_equal(demo_state_rows(pong_demos, 5), rows)
    assert len(demo_state_rows(pong_demos, len(decisions) + 10)) == len(decisions)

    seen = []
    real = inspect_cli.saliency_maps
    monkeypatch.setattr(
        inspect_cli, "saliency_maps", lambda n, p: seen.append(p.clone()) or real(n, p)
    )
    networks = [CheckpointNetwork(Path("x.pt"), network, "Pong", EnvConfig(), "x")]
    fig = inspect_cli.inspect_networks(networks, pong_demos, states=5)
    # the 88x88 stacks pre-training and the SIL memory build from the demonstrations
    torch.testing.assert_close(seen[0], pong_demos.frame_stacks(rows, 88, 4))
    assert len(fig.axes) == 5 * (1 + len(MAP_TITLES))
    assert fig.axes[0].get_ylabel() == f"ep 2 step {int(pong_demos.data['step'][rows[0]])}"


# -- the command --------------------------------------------------------------------------
def run_module(module: str, *args: str, cwd: Path, demo_cache: Path) -> str:
    env = {**os.environ, "TORCHRL_SAEV_DEMO_CACHE": str(demo_cache)}
    env.pop("HYDRA_FULL_ERROR", None)
    proc = subprocess.run(
        [sys.executable, "-m", f"torchrl_saev.{module}", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


@pytest.mark.slow
def test_the_command_draws_the_grid_of_a_fresh_pre_training(tmp_path, demo_root, demo_cache):
    run_module(
        "pretrain",
        "game=Pong",
        "pretrain=sl",
        "pretrain.updates=20",
        f"demos.root={demo_root}",
        "demos.download=false",
        "demos.episodes=[2]",
        f"run_dir={tmp_path / 'pre'}",
        f"pretrain.cache_dir={tmp_path / 'cache'}",
        cwd=tmp_path,
        demo_cache=demo_cache,
    )
    (cached,) = (tmp_path / "cache").glob("Pong_sl_*.pt")
    printed = run_module(
        "inspect",
        str(tmp_path / "pre"),
        str(cached),
        "--game",
        "Pong",
        "--root",
        str(demo_root),
        "--episodes",
        "2",
        "--states",
        "3",
        "--labels",
        "run",
        "cache",
        "--out",
        "out/grid.png",
        cwd=tmp_path,
        demo_cache=demo_cache,
    )
    assert printed.strip() == "out/grid.png"
    width, height = Image.open(tmp_path / "out" / "grid.png").size
    # 1.5-inch cells at 120 dpi: 1 + 2 x 3 columns, 3 rows plus an inch of titles
    assert (width, height) == (round(1.5 * 7 * 120), round((1.5 * 3 + 1.0) * 120))
