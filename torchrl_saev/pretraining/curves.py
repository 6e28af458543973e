"""``<run_dir>/pretrain/curves.png``: each loss term and the accuracy against updates.

The values are the ones the pre-training logs (training every ``log_interval`` updates,
held-out every ``eval_interval``); they are kept in the checkpoint as a
:class:`PretrainHistory`, so the figure is whole after a resume and whatever the
logger backend is.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping
from pathlib import Path

from matplotlib.figure import Figure


class PretrainHistory:
    """``{"train/loss": [(update, value), ...], "holdout/accuracy": [...], ...}``."""

    def __init__(self, series: Mapping[str, list] | None = None):
        self.series: dict[str, list[tuple[int, float]]] = defaultdict(list)
        for name, points in (series or {}).items():
            self.series[name] = [(int(u), float(v)) for u, v in points]

    def add(self, prefix: str, values: Mapping[str, float], update: int) -> None:
        for key, value in values.items():
            self.series[f"{prefix}/{key}"].append((update, float(value)))

    def state_dict(self) -> dict[str, list[tuple[int, float]]]:
        return {name: list(points) for name, points in self.series.items()}

    def panels(self) -> dict[str, dict[str, list[tuple[int, float]]]]:
        """``{term: {"train": points, "holdout": points}}``, accuracy first."""
        out: dict[str, dict[str, list]] = defaultdict(dict)
        for name, points in self.series.items():
            prefix, term = name.split("/", 1)
            out[term][prefix] = points
        return dict(sorted(out.items(), key=lambda item: (item[0] != "accuracy", item[0])))


def plot_pretraining(history: PretrainHistory, path: str | Path, title: str = "") -> Path:
    """Draws one panel per logged term (training and held-out lines) into ``path``."""
    panels = history.panels()
    if not panels:
        raise ValueError(f"no pre-training values to draw into {path}")
    columns = min(3, len(panels))
    rows = -(-len(panels) // columns)
    # a Figure without pyplot: headless, and nothing left open in a long training process
    fig = Figure(figsize=(4.2 * columns, 3.0 * rows))
    axes = fig.subplots(rows, columns, squeeze=False)
    for ax, (term, lines) in zip(axes.flat, panels.items(), strict=False):
        for prefix, points in sorted(lines.items()):
            updates, values = zip(*points, strict=True)
            ax.plot(updates, values, label="held out" if prefix == "holdout" else "training")
        ax.set_title(term)
        ax.set_xlabel("updates")
        ax.grid(alpha=0.3)
        if term != "accuracy" and all(v > 0 for ls in lines.values() for _, v in ls):
            ax.set_yscale("log")  # the terms fall over orders of magnitude
        ax.legend(fontsize="small")
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path
