"""CI runs every notebook with small budgets, injecting values into its ``parameters`` cell."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbformat import NotebookNode

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def inject_parameters(notebook: NotebookNode, parameters: dict[str, object]) -> None:
    """Adds a cell setting ``parameters`` right after the cell tagged ``parameters``.

    As papermill does; each name must be one the parameters cell defines, so a renamed
    parameter fails here instead of being silently ignored.
    """
    index = next(
        i for i, c in enumerate(notebook.cells) if "parameters" in c.metadata.get("tags", [])
    )
    defined = set(re.findall(r"^(\w+)\s*=", notebook.cells[index].source, flags=re.M))
    unknown = set(parameters) - defined
    if unknown:
        raise KeyError(f"not in the parameters cell: {sorted(unknown)} (it has {sorted(defined)})")
    source = "\n".join(f"{name} = {value!r}" for name, value in parameters.items())
    cell = nbformat.v4.new_code_cell(source, metadata={"tags": ["injected-parameters"]})
    notebook.cells.insert(index + 1, cell)


def run_notebook(name: str, parameters: dict[str, object], cwd: Path) -> NotebookNode:
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    inject_parameters(notebook, parameters)
    client = NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}
    )
    client.execute()
    return notebook


def text_of(notebook: NotebookNode) -> str:
    """Everything the notebook printed or displayed as text or Markdown."""
    parts = []
    for cell in notebook.cells:
        for out in cell.get("outputs", []):
            parts.append(out.get("text", ""))
            data = out.get("data", {})
            parts += [data.get("text/plain", ""), data.get("text/markdown", "")]
    return "\n".join(parts)


def images_in(notebook: NotebookNode) -> int:
    return sum(
        "image/png" in out.get("data", {})
        for cell in notebook.cells
        for out in cell.get("outputs", [])
    )


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.name)
def test_notebooks_are_stored_without_outputs(path: Path) -> None:
    notebook = nbformat.read(path, as_version=4)
    nbformat.validate(notebook)
    code = [c for c in notebook.cells if c.cell_type == "code"]
    assert all(not c.outputs and c.execution_count is None for c in code)
    assert sum("parameters" in c.metadata.get("tags", []) for c in code) == 1


def test_inject_parameters_rejects_unknown_names() -> None:
    notebook = nbformat.read(NOTEBOOKS / "03_results.ipynb", as_version=4)
    with pytest.raises(KeyError, match="SWEEP_DIR"):
        inject_parameters(notebook, {"SWEEP_DIR": "x"})


def write_run(root: Path, game: str, seed: int, algo_label: str, pretrain: str, rows) -> None:
    root.mkdir(parents=True)
    label = {"none": "null", "sl": "'[SL]'"}[pretrain]
    root.joinpath("config.yaml").write_text(
        f"game: {game}\nseed: {seed}\nalgo:\n  label: {algo_label}\n"
        f"pretrain:\n  name: {pretrain}\n  label: {label}\ntransfer:\n  name: all\n"
    )
    lines = ["step,score,games,wall_time"] + [f"{s},{v},1,0.0" for s, v in rows]
    root.joinpath("scores.csv").write_text("\n".join(lines) + "\n")


def test_results_notebook_draws_a_synthetic_sweep(tmp_path: Path) -> None:
    sweep = tmp_path / "multirun" / "2024-01-01" / "00-00-00"
    write_run(sweep / "0", "Pong", 0, "A3C", "none", [(0, -21), (10, -11)])
    write_run(sweep / "1", "Pong", 1, "A3C", "none", [(0, -19), (10, -15)])
    write_run(sweep / "2", "Pong", 0, "A3CTB+SIL", "sl", [(0, -10), (10, 5)])
    notebook = run_notebook(
        "03_results.ipynb",
        {"SWEEP_DIRS": [str(sweep)], "STEPS": [10], "THRESHOLD": -12.0},
        tmp_path,
    )
    text = text_of(notebook)
    # A3C at 10: mean(-11, -15) = -13, population std 2; AUC per seed (-21-11)/2 = -16 and
    # (-19-15)/2 = -17; only seed 0 reaches -12 (at step 10)
    assert "| A3C | 2 | -13.0 ± 2.0 | -13.0 ± 2.0 | 10 | -16.5 ± 0.5 | 10 ± 0 (1/2) |" in text
    assert "| [SL] | 1 | 5.0 ± 0.0 |" in text
    assert "Pong       A3C                seeds [0, 1], up to step 10" in text
    # every method, then Figure 1 (A3C) and Figure 2 ([SL]); the baseline is in neither
    assert images_in(notebook) == 3


@pytest.mark.slow
def test_02_reuse_losses_notebook_runs_with_a_small_budget(tmp_path: Path) -> None:
    notebook = run_notebook(
        "02_reuse_losses.ipynb",
        {
            "DEMO_EPISODES": 2,
            "PRETRAIN_UPDATES": 10,
            "FRAMES": 400,
            "FRAMES_PER_BATCH": 200,
            "EVAL_EPISODES": 1,
        },
        tmp_path,
    )
    text = text_of(notebook)
    assert re.search(r"^2 demonstration episodes, \d+ states", text, flags=re.M)
    assert re.search(r"update +10: supervised \d+\.\d+ value +\d+\.\d+ accuracy", text)
    assert re.search(r"^\[SL\+V\] \+ PPO\+SIL: \d+\.\d$", text, flags=re.M)
    assert re.search(r"^PPO from scratch: \d+\.\d$", text, flags=re.M)
    # ClipPPOLoss with the h value estimator trained a critic in h-space: CartPole's returns
    # (rewards scaled by 0.1) are at most 10, so h-space values and returns stay below
    # h(10) = 2.4, and the returns are smaller than the raw ones
    values = re.search(
        r"^the critic's h-space values of the demonstration states: mean (-?\d+\.\d+) "
        r"\(their returns: mean (\d+\.\d+) in h-space, (\d+\.\d+) raw\)$",
        text,
        flags=re.M,
    )
    assert values, text
    value, h_return, raw_return = map(float, values.groups())
    assert abs(value) < 2.4 and 0 < h_return < min(2.4, raw_return)
    assert re.search(r"^PPO\+SIL with h: \d+\.\d$", text, flags=re.M)
    assert images_in(notebook) == 1


@pytest.mark.slow
def test_demonstrations_notebook_on_one_episode_per_game(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, demo_root: Path
) -> None:
    monkeypatch.setenv("TORCHRL_SAEV_DEMO_ROOT", str(demo_root))
    notebook = run_notebook(
        "01_demonstrations.ipynb",
        {"EPISODES": {"MsPacman": [1], "Pong": [2]}, "CACHE_DIR": str(tmp_path / "cache")},
        tmp_path,
    )
    text = text_of(notebook)
    assert "AtariHumanDemos(game='MsPacman', states=1234, episodes=(1,)" in text
    assert re.search(r"^MsPacman +[\d,]+ +[\d,]+ +1,234 +1$", text, flags=re.M)
    assert images_in(notebook) == 4  # frames, one network input, actions, returns


@pytest.mark.slow
def test_inspect_notebook_draws_the_grid_of_fresh_pre_trainings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, demo_root: Path, demo_cache: Path
) -> None:
    monkeypatch.setenv("TORCHRL_SAEV_DEMO_ROOT", str(demo_root))
    monkeypatch.setenv("TORCHRL_SAEV_DEMO_CACHE", str(demo_cache))
    notebook = run_notebook(
        "04_inspect.ipynb", {"EPISODES": [2], "UPDATES": 5, "STATES": 2}, tmp_path
    )
    text = text_of(notebook)
    assert "[SL]: sl/pretrain/last.pt" in text and "[SL+V+AE]: sl_v_ae/pretrain/last.pt" in text
    assert "columns (labels read from the checkpoints): [SL] 5 updates, [SL+V+AE] 5 updates" in text
    assert images_in(notebook) == 1  # the grid
