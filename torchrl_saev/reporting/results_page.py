"""The published results (``docs/results.md``): small copies of a study's runs, and the
page's tables drawn from them.

A run directory holds checkpoints and logs too large to publish; the page cites a small
copy of each run instead, ``<results>/runs/<run name>/``: its ``scores.csv``,
``config.yaml``, ``provenance.yaml``, ``head_start.csv`` where it was probed
(``transfer.probe.interval``) and ``summary.yaml`` (agent steps/s, the SIL:A3C sample
ratio and wall time, read from the training log, and the run's command). Beside them,
``random.csv`` (:mod:`~torchrl_saev.reporting.random_policy`), ``pretrain.csv`` (each
pre-training's final accuracy, loss terms and wall time), ``demos.csv`` (the
demonstrations' scores, the paper's Table 1) and ``pretrained/`` (the published networks
and their manifest, :mod:`~torchrl_saev.reporting.published_networks`).

    python -m torchrl_saev.reporting.results_page collect <sweep or run dirs> --into docs/results
    python -m torchrl_saev.reporting.results_page pretrain <pretrain run dir> --into docs/results
    python -m torchrl_saev.reporting.results_page publish <pretrain run dir> --name <short name> \
        --into docs/results
    python -m torchrl_saev.reporting.results_page demos --root <demos root> --into docs/results
    python -m torchrl_saev.reporting.results_page tables docs/results

``python -m torchrl_saev.reporting.pages docs/results`` draws from these files the interval
statistics over seeds and their figures (``docs/results/stats``) and every table of the
documentation pages (:mod:`~torchrl_saev.reporting.pages`); ``tests/test_results_page.py``
checks that it changes nothing, and the score tables against the copied ``scores.csv``
files they cite.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

import torchrl_saev.pretraining.published as published
from torchrl_saev.artefacts.run_dir import RunDir, setting
from torchrl_saev.reporting.published_networks import (
    PRETRAINED,
    STEP0_STEPS,
    made_by,
    network_cell,
    networks_table,
    publish_run,
)
from torchrl_saev.reporting.runs import (
    ReportError,
    format_steps,
    markdown_row,
    method_sort_key,
    read_scalar,
    read_scores,
    run_config,
    run_identity,
)
from torchrl_saev.reporting.training_log import training_scalars

SUMMARY = "summary.yaml"
PRETRAIN_HEADER = (
    "game",
    "pretraining",
    "updates",
    "accuracy",
    "losses",
    "wall_time_s",
    "source",
    "network",
    "beside",
)
#: the last logged points averaged for a pre-training's "final" numbers (its log lines
#: are single minibatches of 32, too noisy alone)
FINAL_POINTS = 10


def _command(run: RunDir) -> str:
    """The command that trains this run alone: Hydra's record of the job's overrides."""
    overrides = run.path / ".hydra" / "overrides.yaml"
    args = yaml.safe_load(overrides.read_text()) if overrides.is_file() else []
    return " ".join(["python -m torchrl_saev.train", *args])


def run_summary(run: RunDir) -> dict:
    """A run's agent steps/s (median of its logged windows), last SIL:A3C sample ratio,
    wall time and steps at its last testing score, and its command."""
    speeds = [v for _, v in training_scalars(run, "train/steps_per_s")]
    ratio = training_scalars(run, "sil/sample_ratio")
    with open(run.scores, newline="") as f:
        rows = [r for r in csv.DictReader(f) if None not in r.values()]
    return {
        "steps": int(rows[-1]["step"]) if rows else 0,
        "wall_time_s": float(rows[-1]["wall_time"]) if rows else 0.0,
        "steps_per_s": round(statistics.median(speeds), 1) if speeds else None,
        "sil_sample_ratio": round(ratio[-1][1], 3) if ratio else None,
        "command": _command(run),
    }


def collect_run(run: RunDir, into: Path, beside: str = "") -> Path:
    """Copies what the page cites of ``run`` into ``<into>/runs/<run name>/``; ``beside``:
    what else ran on the machine meanwhile (an A3C+SIL run's result depends on it)."""
    dest = RunDir(Path(into) / "runs" / run.path.name)
    dest.path.mkdir(parents=True, exist_ok=True)
    for source, target in (
        (run.scores, dest.scores),
        (run.config, dest.config),
        (run.provenance, dest.provenance),
        (run.head_start, dest.head_start),
    ):
        if source.is_file():
            shutil.copyfile(source, target)
    summary = {**run_summary(run), **({"beside": beside} if beside else {})}
    (dest.path / SUMMARY).write_text(yaml.safe_dump(summary, sort_keys=False))
    return dest.path


def pretrain_row(
    run_dir: Path, wall_time_s: float | None = None, network: str = "", beside: str = ""
) -> dict:
    """A pre-training run's final numbers: the mean of its last :data:`FINAL_POINTS`
    logged accuracies and loss terms, its update count and wall time (``wall_time_s``
    when its checkpoint predates the stored one); ``network``: the published network's
    short name, ``beside``: what else ran on the machine meanwhile (a pre-training's
    result does not depend on it, its wall time does)."""
    from torchrl_saev.artefacts.checkpoint import load_checkpoint

    run = RunDir(run_dir)
    state = load_checkpoint(run.pretrain_checkpoint)
    config = state["config"]
    folder = run.logs / "pretrain" / "scalars" / "train"
    means = {}
    for path in sorted(folder.glob("*.csv")):
        values = [v for _, v in read_scalar(path)[-FINAL_POINTS:]]
        if values:
            means[path.stem] = statistics.fmean(values)
    wall = state.get("wall_time", wall_time_s)
    return {
        "game": config["game"],
        "pretraining": config["pretrain"]["label"],
        "updates": int(state["update"]),
        "accuracy": round(means.pop("accuracy", float("nan")), 4),
        "losses": " ".join(f"{k}={v:.4g}" for k, v in means.items()),
        "wall_time_s": "" if wall is None else round(float(wall)),
        "source": "checkpoint" if "wall_time" in state else "given",
        "network": network,
        "beside": beside,
    }


DEMOS_HEADER = ("game", "ids", "episodes", "states", "min", "mean", "max")


def demos_row(root: Path, game: str) -> dict:
    """The paper's demonstrations of ``game`` from its ``demo.db``: Table 1's numbers."""
    from torchrl_saev.data import PAPER_EPISODES
    from torchrl_saev.data.layout import DEMO_DB, game_folder, read_demo_db, select_records

    db = game_folder(root, game) / DEMO_DB
    ids = PAPER_EPISODES[game]
    records = select_records(read_demo_db(db, game), ids, db)
    scores = [r.score for r in records]
    return {
        "game": game,
        "ids": ",".join(str(r.id) for r in records),
        "episodes": len(records),
        "states": sum(r.states for r in records),
        "min": min(scores),
        "mean": round(statistics.fmean(scores), 1),
        "max": max(scores),
    }


def _append_csv(path: Path, header: Sequence[str], row: dict) -> None:
    """Appends ``row``; a file of an older header is rewritten with ``header`` first (its
    rows keep their values, blank in the new columns)."""
    old = _read_csv(path)
    if old and list(old[0]) != list(header):
        path.unlink()
        for kept in old:
            _append_csv(path, header, {k: kept.get(k) or "" for k in header})
    new = not path.exists()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=header)
        if new:
            writer.writeheader()
        writer.writerow(row)


def _read_csv(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# -- the tables -------------------------------------------------------------------------
class PublishedRun:
    """One run's copy under ``<results>/runs/``."""

    def __init__(self, path: Path):
        self.path = path
        run = RunDir(path)
        config = run_config(run)
        self.game, self.seed, self.method = run_identity(config, run.config)
        steps, scores = read_scores(run.scores)
        self.scores = dict(zip(steps.tolist(), scores.tolist(), strict=True))
        summary = path / SUMMARY
        self.summary = yaml.safe_load(summary.read_text()) if summary.is_file() else {}
        prov = yaml.safe_load(run.provenance.read_text()) if run.provenance.is_file() else None
        self.starts = prov or []
        self.testing = (int(setting(config, "eval.steps")), int(setting(config, "eval.num_envs")))
        self.pretrained = setting(config, "pretrain.name", default="none") != "none"


def published_runs(results: Path) -> list[PublishedRun]:
    runs = [PublishedRun(p.parent) for p in sorted(Path(results, "runs").glob("*/scores.csv"))]
    if not runs:
        raise ReportError(f"{results}/runs holds no run (collect them first)")
    return sorted(runs, key=lambda r: (r.game, method_sort_key(r.method), r.seed))


#: the folders under a results folder that hold collected runs (``<folder>/runs/*``): the
#: study's and the head-start candidates'
RUN_FOLDERS = (".", "head_start")


def all_runs(results: Path) -> list[PublishedRun]:
    """Every collected run under ``results``, in the tables' order."""
    runs = [
        run
        for folder in RUN_FOLDERS
        if (Path(results) / folder / "runs").is_dir()
        for run in published_runs(Path(results) / folder)
    ]
    return sorted(runs, key=lambda r: (r.game, method_sort_key(r.method), r.seed))


def study_runs(results: Path) -> list[PublishedRun]:
    """The runs that reached their game's last test (not the candidates' shorter screens)."""
    runs = all_runs(results)
    last: dict[str, int] = {}
    for run in runs:
        last[run.game] = max(last.get(run.game, 0), max(run.scores))
    return [r for r in runs if format_steps(max(r.scores)) == format_steps(last[r.game])]


def _link(run: PublishedRun, results: Path) -> str:
    """The run's folder relative to ``results`` (where the runs page sits)."""
    return f"`{run.path.relative_to(results).as_posix()}`"


def score_table(runs: Sequence[PublishedRun], game: str, results: Path) -> list[str]:
    """Each run's testing score at every evaluation (a blank where it has none), the
    random policy's and the demonstrations' on the same game."""
    mine = [r for r in runs if r.game == game]
    steps = sorted({s for r in mine for s in r.scores})
    lines = [
        markdown_row(["method", "seed", *map(format_steps, steps), "run"]),
        markdown_row(["---"] * (len(steps) + 3)),
    ]
    for run in mine:
        cells = [f"{run.scores[s]:.1f}" if s in run.scores else "" for s in steps]
        lines.append(markdown_row([run.method, run.seed, *cells, _link(run, results)]))
    for row in _read_csv(results / "random.csv"):
        if row["game"] == game:
            label = f"random policy ({int(row['steps']):,} steps, {row['games']} games)"
            lines.append(
                markdown_row([label, "", f"{float(row['score']):.1f}", *[""] * len(steps)])
            )
    for row in _read_csv(results / "demos.csv"):
        if row["game"] == game:
            label = f"human demonstrations, ids {row['ids']} (Table 1: min / mean / max)"
            scores = f"{row['min']} / {row['mean']} / {row['max']}"
            lines.append(markdown_row([label, "", scores, *[""] * len(steps)]))
    return lines


RUNS_HEADER = (
    "run",
    "method",
    "seed",
    "network",
    "started",
    "commit",
    "machine",
    "wall time",
    "agent steps/s",
    "SIL:A3C",
    "what else ran",
    "command",
)


def runs_table(runs: Sequence[PublishedRun], results: Path) -> list[str]:
    """Per run, from its ``summary.yaml`` and ``provenance.yaml``: the network it started
    from, when and where it started (commit, machine), its wall time, agent steps/s and
    SIL:A3C ratio, what else ran beside it and its command."""
    lines = [markdown_row(RUNS_HEADER), markdown_row(["---"] * len(RUNS_HEADER))]
    for run in runs:
        s = run.summary
        first = run.starts[0] if run.starts else {}
        machine = f"{first.get('cpus', '?')} cores, {first.get('cpu', '?')}"
        commit = str(first.get("commit") or "?")[:7] + (
            " (modified)" if first.get("modified") else ""
        )
        hours = (s.get("wall_time_s") or 0) / 3600
        lines.append(
            markdown_row(
                [
                    _link(run, results),
                    run.method,
                    run.seed,
                    network_cell(first, run.pretrained),
                    str(first.get("started", "?"))[:16].replace("T", " "),
                    commit,
                    machine,
                    f"{hours:.2f} h",
                    s.get("steps_per_s", ""),
                    s.get("sil_sample_ratio", ""),
                    s.get("beside") or "not recorded",
                    f"`{s.get('command', '')}`",
                ]
            )
        )
    return lines


def pretrain_table(results: Path) -> list[str]:
    rows = _read_csv(results / "pretrain.csv")
    lines = [
        markdown_row(
            [
                "game",
                "pre-training",
                "updates",
                "training accuracy (last 1,000 updates)",
                "loss terms (last 1,000 updates)",
                "wall time",
                "published network",
                "what else ran",
            ]
        ),
        markdown_row(["---"] * 8),
    ]
    for r in rows:
        wall = f"{int(r['wall_time_s']) / 60:.0f} min" if r["wall_time_s"] else "?"
        network = f"`{r['network']}`" if r.get("network") else "not published"
        cells = [r["game"], r["pretraining"], r["updates"], r["accuracy"], r["losses"], wall]
        lines.append(markdown_row([*cells, network, r.get("beside") or "not recorded"]))
    return lines


def tables(results: Path) -> str:
    """The runs page's tables, as markdown: each game's testing scores of the study's runs,
    every run's provenance, the pre-trainings and the published networks."""
    results = Path(results)
    study = study_runs(results)
    out = []
    for game in sorted({r.game for r in study}):
        protocol = {r.testing for r in study if r.game == game}
        tested = ", ".join(f"{s:,}-step tests on {n} env" for s, n in sorted(protocol))
        out += [f"### {game}: testing score ({tested})", "", *score_table(study, game, results), ""]
    out += ["### Runs", "", *runs_table(all_runs(results), results), ""]
    if (results / "pretrain.csv").is_file():
        out += ["### Pre-training", "", *pretrain_table(results), ""]
    if published.read_manifest(results / PRETRAINED):
        out += ["### Published pre-trained networks", "", *networks_table(results), ""]
    return "\n".join(out).rstrip("\n")


RESULTS_FOLDER = "the results folder, e.g. docs/results"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m torchrl_saev.reporting.results_page")
    commands = parser.add_subparsers(dest="action", required=True)
    collect = commands.add_parser("collect", help="copy runs' small files into <into>/runs")
    collect.add_argument("paths", nargs="+", type=Path)
    collect.add_argument("--into", type=Path, required=True, help=RESULTS_FOLDER)
    collect.add_argument("--beside", default="", help="what else ran on the machine meanwhile")
    pretrain = commands.add_parser("pretrain", help="append a pre-training to pretrain.csv")
    pretrain.add_argument("run_dir", type=Path)
    pretrain.add_argument("--into", type=Path, required=True, help=RESULTS_FOLDER)
    pretrain.add_argument("--wall-time", type=float, default=None, help="seconds, if unknown")
    pretrain.add_argument("--network", default="", help="its published network's short name")
    pretrain.add_argument("--beside", default="", help="what else ran on the machine meanwhile")
    publish = commands.add_parser("publish", help="publish a pre-training's network")
    publish.add_argument("run_dir", type=Path)
    publish.add_argument("--name", required=True, help="short name, e.g. MsPacman_sl_v_ae_s0")
    publish.add_argument(
        "--into",
        type=Path,
        required=True,
        help=f"{RESULTS_FOLDER}: the network goes in <into>/pretrained",
    )
    publish.add_argument("--test-steps", type=int, default=STEP0_STEPS)
    for key in ("command", "commit", "machine"):
        publish.add_argument(f"--{key}", help=f"the pre-training's {key}, if not recorded")
    demos = commands.add_parser("demos", help="write demos.csv (Table 1) from demo.db")
    demos.add_argument("--root", type=Path, required=True)
    demos.add_argument("--game", nargs="+", default=["MsPacman", "Pong"])
    demos.add_argument("--into", type=Path, required=True)
    show = commands.add_parser("tables", help="print the runs page's tables")
    show.add_argument("results", type=Path)
    args = parser.parse_args(argv)
    if args.action == "collect":
        for path in args.paths:
            for run in RunDir.find(path):
                print(collect_run(run, args.into, args.beside))
    elif args.action == "demos":
        for game in args.game:
            _append_csv(args.into / "demos.csv", DEMOS_HEADER, demos_row(args.root, game))
    elif args.action == "pretrain":
        row = pretrain_row(args.run_dir, args.wall_time, args.network, args.beside)
        _append_csv(args.into / "pretrain.csv", PRETRAIN_HEADER, row)
    elif args.action == "publish":
        given = {k: getattr(args, k) for k in ("command", "commit", "machine")}
        made = {
            "accuracy": pretrain_row(args.run_dir)["accuracy"],
            **made_by(args.run_dir, given),
        }
        entry = publish_run(args.run_dir, args.into, args.name, made, args.test_steps)
        print(yaml.safe_dump({args.name: entry}, sort_keys=False))
    else:
        print(tables(args.results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
