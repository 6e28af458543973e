"""The head-start candidates' tables (``+sweep=head_start``): per run, its testing
score at each test with its agent steps/s, and what the probe measured of its policy at
those steps (KL from the transferred policy, accuracy on the demonstrators' actions,
entropy).

The runs are the small copies that ``results_page collect <sweep dir> --into <folder>``
writes under ``<folder>/runs/`` (``head_start.csv`` beside ``scores.csv``); ``--reference``
adds other collected runs (the paper's method and the baselines of the study), their
scores cut at the candidates' last test (their agent steps/s stay those of the whole run):

    python -m torchrl_saev.reporting.head_start_table docs/results/head_start \
        --reference docs/results/runs/MsPacman_sl_v_ae_all_s0 docs/results/runs/MsPacman_baseline_s0
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from pathlib import Path

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.reporting.results_page import PublishedRun, published_runs
from torchrl_saev.reporting.runs import format_steps, markdown_row

#: what the probe's cell shows at a test, in this order
PROBED = ("kl", "demo_accuracy", "entropy")


def probe_rows(run: Path) -> list[dict[str, float]]:
    """The rows of a run's ``head_start.csv`` (none without one)."""
    path = RunDir(run).head_start
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def nearest_row(rows: Sequence[dict[str, float]], step: int) -> dict[str, float] | None:
    """The probe's row nearest to ``step`` (the probe writes every ``interval`` steps, a
    test lands at the first batch past its own)."""
    return min(rows, key=lambda r: abs(r["step"] - step), default=None)


def column_labels(runs: Sequence[PublishedRun]) -> list[str]:
    """The candidates' test steps as the tables' columns (``100k`` for 100,160)."""
    steps = sorted({s for r in runs for s in r.scores})
    return list(dict.fromkeys(format_steps(s) for s in steps))


def score_rows(runs: Sequence[PublishedRun], references: Sequence[PublishedRun]) -> list[str]:
    """Testing score per test step (the candidates' steps) and agent steps/s."""
    last = max(s for r in runs for s in r.scores)
    labels = column_labels(runs)
    lines = [
        markdown_row(["run", *labels, "agent steps/s"]),
        markdown_row(["---"] * (len(labels) + 2)),
    ]
    for run, cut in [(r, False) for r in runs] + [(r, True) for r in references]:
        by_label = {format_steps(s): v for s, v in run.scores.items() if s <= last or not cut}
        cells = [f"{by_label[k]:.1f}" if k in by_label else "" for k in labels]
        name = f"`{run.path.name}`" + (f" (its first {labels[-1]})" if cut else "")
        lines.append(markdown_row([name, *cells, run.summary.get("steps_per_s", "")]))
    return lines


def probe_table(runs: Sequence[PublishedRun]) -> list[str]:
    """Per candidate with a probe, at each test step: KL / demo accuracy / entropy."""
    labels = column_labels(runs)
    lines = [
        markdown_row(["run (KL / demo accuracy / entropy)", *labels]),
        markdown_row(["---"] * (len(labels) + 1)),
    ]
    for run in runs:
        rows = probe_rows(run.path)
        if not rows:
            continue
        at = {format_steps(step): nearest_row(rows, step) for step in run.scores}
        cells = [" / ".join(f"{at[k][p]:.3f}" for p in PROBED) if k in at else "" for k in labels]
        lines.append(markdown_row([f"`{run.path.name}`", *cells]))
    return lines


def candidate_tables(folder: Path, references: Sequence[Path] = ()) -> str:
    """Both tables as markdown."""
    runs = published_runs(folder)  # <folder>/runs/*, as the results page reads its own
    refs = [PublishedRun(Path(p)) for p in references]
    out = ["Testing score", "", *score_rows(runs, refs), ""]
    probed = probe_table(runs)
    if len(probed) > 2:  # more than its header
        out += ["The probe at each test", "", *probed, ""]
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m torchrl_saev.reporting.head_start_table")
    parser.add_argument("folder", type=Path, help="holds runs/<candidate run>/")
    parser.add_argument("--reference", nargs="*", type=Path, default=[])
    args = parser.parse_args(argv)
    print(candidate_tables(args.folder, args.reference))
    return 0


if __name__ == "__main__":
    sys.exit(main())
