"""A run's training log (the CSV logger's scalars) and the figure ``report`` draws from it:
agent steps/s and the SIL:A3C sample ratio against agent steps, one line per run, so a
slow or starved run shows as such beside its learning curve."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from torchrl_saev.artefacts.run_dir import RunDir, setting
from torchrl_saev.reporting.runs import format_steps, read_scalar

PANELS = (
    ("train/steps_per_s", "agent steps/s"),
    ("sil/sample_ratio", "SIL:A3C samples"),
)


def logger_dir(run: RunDir) -> Path:
    """The run's ``logger.dir`` when it still exists, else ``<run>/logs`` (a copied or
    moved run keeps the path it was trained with)."""
    configured = setting(run.read_config(), "logger.dir") if run.config.is_file() else None
    return Path(configured) if configured and Path(configured).is_dir() else run.logs


def training_scalars(run: RunDir, name: str) -> list[tuple[int, float]]:
    """The ``(step, value)`` points of the training log's ``name`` (e.g.
    ``"train/steps_per_s"``); none when the run logged no CSV."""
    return read_scalar(logger_dir(run) / "train" / "scalars" / f"{name}.csv")


def plot_training_log(runs: Iterable[RunDir]) -> Figure | None:
    """Steps/s and the SIL:A3C sample ratio of each run with a CSV training log; ``None``
    when no run has one."""
    logs = {run: {name: training_scalars(run, name) for name, _ in PANELS} for run in runs}
    logs = {run: series for run, series in logs.items() if any(series.values())}
    if not logs:
        return None
    fig = Figure(figsize=(11, 3.6))
    axes = fig.subplots(1, len(PANELS), squeeze=False)[0]
    for ax, (name, label) in zip(axes, PANELS, strict=True):
        for run, series in logs.items():
            points = series[name]
            if points:
                steps, values = zip(*points, strict=True)
                ax.plot(steps, values, label=run.path.name, linewidth=1)
        ax.set_title(label)
        ax.set_xlabel("agent steps")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: format_steps(x)))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize="x-small", loc="best")
    fig.tight_layout()
    return fig
