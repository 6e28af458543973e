"""The report: run discovery, labels, seed statistics, table, figure and errors."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser

from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.report import build_report, main, parse_steps
from torchrl_saev.reporting import (
    PAPER_FIGURES,
    ReportError,
    compute_curves,
    find_runs,
    format_steps,
    group_runs,
    load_run,
    markdown_table,
    mean_curve,
    method_label,
    normalised_auc,
    paper_figures,
    plot_curves,
    score_at,
    steps_to_threshold,
    summarise_runs,
)
from torchrl_saev.reporting.curves import LEGEND_INSIDE_MAX
from torchrl_saev.reporting.runs import head_start_label
from torchrl_saev.reporting.runs import testing_protocol as protocol_of
from torchrl_saev.reporting.training_log import plot_training_log
from torchrl_saev.training.config import HeadStartConfig

HEADER = "step,score,games,wall_time"
CONF = Path(__file__).resolve().parents[1] / "conf"


def write_run(
    root: Path,
    name: str,
    rows: list[tuple[float, float]],
    *,
    game: str = "Pong",
    seed: int = 0,
    algo: tuple[str, str] = ("a3ctb_sil", "A3CTB+SIL"),
    pretrain: tuple[str, str | None] = ("none", None),
    transfer: str = "all",
    head_start: str = "",
    header: str = HEADER,
) -> Path:
    run = root / name
    run.mkdir(parents=True)
    label = f"\n  label: '{pretrain[1]}'" if pretrain[1] else ""
    run.joinpath("config.yaml").write_text(
        f"game: {game}\nseed: {seed}\ntotal_steps: 100\n"
        f"algo:\n  name: {algo[0]}\n  label: {algo[1]}\n"
        f"pretrain:\n  name: {pretrain[0]}{label}\n"
        f"transfer:\n  name: {transfer}\n{head_start}"
    )
    lines = [header] + [f"{s},{v},2,{i * 1.5}" for i, (s, v) in enumerate(rows)]
    run.joinpath("scores.csv").write_text("\n".join(lines) + "\n")
    return run


# Two seeds with different step grids; seed 1 runs further (the other one is "in progress").
SEED0 = [(0, 0.0), (10, 10.0), (20, 30.0)]
SEED1 = [(0, 4.0), (5, 6.0), (20, 12.0), (30, 20.0)]


@pytest.fixture
def two_seeds(tmp_path: Path) -> Path:
    sweep = tmp_path / "multirun" / "2024-01-01" / "12-00-00"
    write_run(sweep, "0_Pong_s0", SEED0, seed=0)
    write_run(sweep, "1_Pong_s1", SEED1, seed=1)
    return sweep


def test_method_label_follows_the_papers_names() -> None:
    assert method_label("A3C", "none", None, "all") == "A3C"
    assert method_label("A3CTB+SIL", "none", "", "no_fc") == "A3CTB+SIL"
    assert method_label("A3CTB+SIL", "sl", "[SL]", "all") == "[SL]"
    assert method_label("A3CTB+SIL", "sl_v", "[SL+V]", "no_fc") == "[SL+V] no fc"
    assert method_label("A3CTB+SIL", "sl_v_ae", "[SL+V+AE]", "no_fc") == "[SL+V+AE] no fc"
    assert method_label("A3CTB+SIL", "ae", "[AE]", "no_fc") == "[AE]"
    # what the evidence study adds to the paper's methods
    assert method_label("A3CTB+SIL", "none", None, "all", True) == "A3CTB+SIL, demos in D"
    assert method_label("A3CTB+SIL", "none", None, "all", False) == "A3CTB+SIL"
    assert method_label("A3CTB+SIL", "sl_v", "[SL+V]", "all", True) == "[SL+V]"
    assert method_label("A3CTB+SIL", "sl_v", "[SL+V]", "all", False) == "[SL+V], D empty"
    with pytest.raises(ReportError, match="pretrain.label"):
        method_label("A3CTB+SIL", "sl", None, "all")


def test_load_run_reads_config_and_scores(tmp_path: Path) -> None:
    path = write_run(
        tmp_path,
        "r",
        SEED1,
        game="PongNoFrameskip-v4",
        seed=3,
        pretrain=("sl", "[SL]"),
        transfer="no_fc",
    )
    run = load_run(path)
    assert (run.game, run.seed, run.method) == ("Pong", 3, "[SL] no fc")
    np.testing.assert_array_equal(run.steps, [0, 5, 20, 30])
    np.testing.assert_array_equal(run.scores, [4.0, 6.0, 12.0, 20.0])


def test_find_runs_groups_by_game_and_method(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    write_run(sweep, "a/0", SEED0, game="Pong", algo=("a3c", "A3C"))
    write_run(sweep, "a/1", SEED0, game="Pong", seed=1, algo=("a3c", "A3C"))
    write_run(sweep, "b", SEED0, game="MsPacman", pretrain=("ae", "[AE]"), transfer="no_fc")
    write_run(sweep, "c", SEED0, game="Pong", pretrain=("sl_v", "[SL+V]"))
    write_run(sweep, "d", SEED0, game="Pong")
    (sweep / "pretrain_cache").mkdir()
    (sweep / "pretrain_cache" / "config.yaml").write_text("game: Pong\n")  # not a run
    # a run named twice (inside the sweep and on its own) counts once
    runs = find_runs([sweep, sweep / "a" / "1"])
    assert len(runs) == 5
    groups = group_runs(runs)
    assert list(groups) == [
        ("MsPacman", "[AE]"),
        ("Pong", "A3C"),
        ("Pong", "A3CTB+SIL"),
        ("Pong", "[SL+V]"),
    ]
    assert [r.seed for r in groups[("Pong", "A3C")]] == [0, 1]


def test_the_head_start_options_name_themselves_after_the_method() -> None:
    off = dict(critic_warmup=0, kl_coeff=0.0, kl_decay_steps=None, kl_target=None)
    assert head_start_label({}) == head_start_label(off) == ""
    assert head_start_label({**off, "kl_coeff": 1.0, "kl_decay_steps": 1_000_000}) == (
        "KL 1 to 0 over 1M"
    )
    assert head_start_label({"kl_coeff": 0.1}) == "KL 0.1"
    assert head_start_label({"kl_coeff": 0.5, "kl_target": 0.02}) == "KL held at 0.02"
    assert head_start_label(
        {
            "critic_warmup": 20_000,
            "square_avg_floor_steps": 300_000,
            "demo_coeff": 1.0,
            "demo_decay_steps": 1_000_000,
            "lr_scale": 0.1,
            "lr_scale_steps": 50_000,
            "hold_square_avg_steps": 20_000,
        }
    ) == (
        "critic warm-up 20k, lr x0.1 for 50k, mean square held 20k, "
        "mean-square floor over 300k, demo NLL 1 to 0 over 1M"
    )
    assert method_label("A3CTB+SIL", "sl", "[SL]", "all", True, "KL 1") == "[SL] + KL 1"
    assert method_label("A3CTB+SIL", "sl", "[SL]", "no_fc", False, "KL 1") == (
        "[SL] no fc, D empty + KL 1"
    )


def test_every_head_start_option_of_the_schema_has_a_label() -> None:
    """A new ``HeadStartConfig`` option must name itself in the report, or its runs would be
    averaged with the paper's method again: each option (its companion settings given a
    value too) gives a label of its own."""
    companions = {"kl_decay_steps", "kl_target", "lr_scale_steps", "demo_decay_steps", "probe"}
    # an option's setting that turns it on, where ``10`` does not
    turned_on = {"lr_scale": {"lr_scale": 0.1, "lr_scale_steps": 10}}
    options = [f.name for f in dataclasses.fields(HeadStartConfig) if f.name not in companions]
    labels = {name: head_start_label(turned_on.get(name, {name: 10})) for name in options}
    assert all(labels.values()), labels
    assert len(set(labels.values())) == len(options), labels


def test_a_head_start_option_makes_a_run_another_method_not_another_seed(tmp_path: Path) -> None:
    kl = "  kl_coeff: 1.0\n  kl_decay_steps: 1000000\n"
    write_run(tmp_path, "paper", SEED0, pretrain=("sl", "[SL]"))
    write_run(tmp_path, "kl", SEED1, pretrain=("sl", "[SL]"), head_start=kl)
    groups = group_runs(find_runs([tmp_path]))
    assert list(groups) == [("Pong", "[SL]"), ("Pong", "[SL] + KL 1 to 0 over 1M")]
    assert [r.path.name for r in groups[("Pong", "[SL] + KL 1 to 0 over 1M")]] == ["kl"]


def test_two_runs_of_one_seed_are_an_error(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    for name in ("a", "b", "c", "d"):
        write_run(sweep, name, [(0, 1.0), (10, float(ord(name)))], seed=0)
    with pytest.raises(ReportError, match=r"two Pong A3CTB\+SIL runs of seed 0: ") as info:
        build_report([sweep], tmp_path / "out")
    assert str(sweep / "a") in str(info.value) and str(sweep / "b") in str(info.value)


def test_a_resumed_copy_counts_once(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    write_run(sweep, "original", SEED1[:2], seed=1)
    write_run(sweep, "resumed_copy", SEED1, seed=1)
    write_run(sweep, "other_seed", SEED0, seed=0)
    with pytest.warns(UserWarning, match=r"original: leaving it out, .*resumed_copy"):
        runs = find_runs([sweep])
    assert sorted(r.path.name for r in runs) == ["other_seed", "resumed_copy"]
    assert summarise_runs(runs, [], None)[0].seeds == 2


def test_mean_curve_interpolates_each_seed_only_over_its_own_data(two_seeds: Path) -> None:
    curve = mean_curve(find_runs([two_seeds]))
    np.testing.assert_array_equal(curve.steps, [0, 5, 10, 20, 30])
    # seed 0 at 5: 5.0 (interpolated); seed 1 at 10: 6 + 6 * 5/15 = 8.0; seed 0 stops at 20
    np.testing.assert_allclose(curve.mean, [2.0, 5.5, 9.0, 21.0, 20.0])
    np.testing.assert_allclose(curve.std, [2.0, 0.5, 1.0, 9.0, 0.0])
    np.testing.assert_array_equal(curve.count, [2, 2, 2, 2, 1])
    assert (curve.game, curve.method, curve.seeds) == ("Pong", "A3CTB+SIL", 2)


def test_auc_threshold_and_score_at_by_hand() -> None:
    steps, scores = np.array([0, 5, 20, 30]), np.array([4.0, 6.0, 12.0, 20.0])
    # (4+6)/2*5 + (6+12)/2*15 + (12+20)/2*10 = 25 + 135 + 160 = 320, over a span of 30
    assert normalised_auc(steps, scores) == pytest.approx(320 / 30)
    assert normalised_auc(np.array([7]), np.array([3.0])) == 3.0
    assert steps_to_threshold(steps, scores, 10.0) == 20
    assert steps_to_threshold(steps, scores, 6.0) == 5
    assert steps_to_threshold(steps, scores, 20.5) is None


def test_summaries_and_table_numbers(two_seeds: Path) -> None:
    runs = find_runs([two_seeds])
    by_seed = sorted(runs, key=lambda r: r.seed)
    assert score_at(by_seed[0], 25) is None
    assert score_at(by_seed[1], 25) == pytest.approx(16.0)
    (summary,) = summarise_runs(runs, steps=[10, 25], threshold=10.0)
    assert summary.at_steps == {10: [10.0, 8.0], 25: [16.0]}
    assert summary.final == [30.0, 20.0]
    assert summary.final_steps == [20, 30]
    np.testing.assert_allclose(summary.auc, [250 / 20, 320 / 30])
    assert summary.to_threshold == [10, 20]

    table = markdown_table([summary], steps=[10, 25], threshold=10.0)
    row = next(line for line in table.splitlines() if line.startswith("| A3CTB+SIL"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    # AUC mean (12.5 + 10.667)/2 = 11.58, std 0.92; steps to 10: mean 15, std 5
    assert cells == [
        "A3CTB+SIL",
        "2",
        "9.0 ± 1.0",
        "16.0 ± 0.0 (1/2)",
        "25.0 ± 5.0",
        "20–30",
        "11.6 ± 0.9",
        "15 ± 5",
    ]
    assert "## Pong" in table and "score @ 25" in table and "steps to score ≥ 10" in table


def test_table_says_not_reached(two_seeds: Path) -> None:
    summaries = summarise_runs(find_runs([two_seeds]), threshold=1000.0)
    assert markdown_table(summaries, threshold=1000.0).splitlines()[-1].endswith("| not reached |")


def test_figure_lines_are_the_computed_means(tmp_path: Path, two_seeds: Path) -> None:
    write_run(two_seeds, "2_MsPacman_a3c", SEED0, game="MsPacman", algo=("a3c", "A3C"))
    curves = compute_curves(find_runs([two_seeds]))
    fig = plot_curves(curves)
    assert [ax.get_title() for ax in fig.axes] == ["MsPacman", "Pong"]
    pong = fig.axes[1]
    assert pong.get_xlabel() == "training steps" and pong.get_ylabel() == "testing score"
    (line,) = pong.lines
    np.testing.assert_allclose(line.get_xdata(), [0, 5, 10, 20, 30])
    np.testing.assert_allclose(line.get_ydata(), [2.0, 5.5, 9.0, 21.0, 20.0])
    assert line.get_label() == "A3CTB+SIL (n=2)"
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), [0.0, 10.0, 30.0])


@pytest.mark.parametrize("methods", [LEGEND_INSIDE_MAX, LEGEND_INSIDE_MAX + 1])
def test_a_crowded_panel_has_its_legend_beside_it_not_over_its_curves(
    tmp_path: Path, methods: int
) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    for seed in range(methods):  # one method per seed: a different pre-training label each
        write_run(tmp_path, f"m{seed}", SEED0, seed=seed, pretrain=("sl", f"[SL] {seed}"))
    fig = plot_curves(compute_curves(find_runs([tmp_path])))
    FigureCanvasAgg(fig).draw()
    (ax,) = fig.axes
    assert len(ax.lines) == methods
    legend_left = ax.get_legend().get_window_extent().x0
    beside = legend_left > ax.get_window_extent().x1
    assert beside == (methods > LEGEND_INSIDE_MAX)


def test_a_method_beyond_the_paper_is_drawn_in_its_paper_methods_colour(tmp_path: Path) -> None:
    pretrained = {"pretrain": ("sl", "[SL]")}
    write_run(tmp_path, "paper", SEED0, **pretrained)
    for name, steps in (("kl_1m", 1_000_000), ("kl_500k", 500_000)):
        head_start = f"  kl_coeff: 1.0\n  kl_decay_steps: {steps}\n"
        write_run(tmp_path, name, SEED1, head_start=head_start, **pretrained)
    write_run(tmp_path, "baseline", SEED1)
    fig = plot_curves(compute_curves(find_runs([tmp_path])))
    lines = {line.get_label().split(" (n=")[0]: line for line in fig.axes[0].lines}
    sl, kl_1m, kl_500k = (
        lines["[SL]"],
        lines["[SL] + KL 1 to 0 over 1M"],
        lines["[SL] + KL 1 to 0 over 500k"],
    )
    assert kl_1m.get_color() == kl_500k.get_color() == sl.get_color()
    assert lines["A3CTB+SIL"].get_color() != sl.get_color()
    # sorted: "... over 1M" before "... over 500k"
    assert [line.get_linestyle() for line in (sl, kl_1m, kl_500k)] == ["-", "--", ":"]
    assert lines["A3CTB+SIL"].get_linestyle() == "-"


def test_build_report_writes_png_svg_and_table(tmp_path: Path, two_seeds: Path) -> None:
    write_run(two_seeds, "3_Pong_new", [], seed=2)  # just started: skipped, not an error
    outputs = build_report([two_seeds], tmp_path / "out", steps=[10], threshold=10.0, svg=True)
    png, svg = outputs.figures
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000
    assert b"<svg" in svg.read_bytes()[:2000]
    assert "| A3CTB+SIL | 2 | 9.0 ± 1.0 |" in outputs.table.read_text()
    assert [p.name for p in outputs.skipped] == ["3_Pong_new"]


def test_cli(tmp_path: Path, two_seeds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    assert main([str(two_seeds), "--out", str(out), "--steps", "10", "--threshold", "5"]) == 0
    assert capsys.readouterr().out.split() == [str(out / "curves.png"), str(out / "results.md")]
    assert main([str(tmp_path / "empty_dir_missing")]) == 2
    assert "not a directory" in capsys.readouterr().err


def test_parse_steps() -> None:
    assert parse_steps("1e6") == 1_000_000
    assert parse_steps("5M") == 5_000_000
    assert parse_steps("500k") == 500_000
    assert parse_steps("2500") == 2500
    for bad in ("abc", "1.5", "-1"):
        with pytest.raises(argparse.ArgumentTypeError, match="step count"):
            parse_steps(bad)
    assert [format_steps(s) for s in (0, 20, 500_000, 2_500_000, 5e7)] == [
        "0",
        "20",
        "500k",
        "2.5M",
        "50M",
    ]


def test_error_for_a_directory_without_runs(tmp_path: Path) -> None:
    (tmp_path / "nothing").mkdir()
    with pytest.raises(ReportError, match=r"nothing: no runs found"):
        find_runs([tmp_path / "nothing"])


def test_error_when_no_run_has_scores(tmp_path: Path) -> None:
    write_run(tmp_path, "r", [])
    with pytest.raises(ReportError, match="has a testing score yet"):
        build_report([tmp_path], tmp_path / "out")


@pytest.mark.parametrize(
    ("header", "body", "message"),
    [
        ("step,score,games", "0,1,2", r"header must be step,score,games,wall_time"),
        ("time,score,games,wall_time", "0,1,2,3", r"header must be"),
        (HEADER, "0,1,2,3\n10,abc,2,3", r"line 3: score='abc' is not a number"),
        (HEADER, "0,1,2,3\n10,nan,2,3", r"line 3: score='nan' is not finite"),
        (HEADER, "0,1,2,3\n10,1,2", r"line 3: expected 4 columns, got 3"),
        (HEADER, "10,1,2,3\n10,2,2,3", r"line 3: step 10 does not increase"),
    ],
)
def test_error_for_a_broken_csv(tmp_path: Path, header: str, body: str, message: str) -> None:
    run = write_run(tmp_path, "broken_run", [])
    (run / "scores.csv").write_text(f"{header}\n{body}\n")
    with pytest.raises(ReportError, match=message) as info:
        find_runs([tmp_path])
    assert str(run / "scores.csv") in str(info.value)


@pytest.mark.parametrize("garbage", [b"\xff\xfe\x00\x81", b"0,1,2,3\x00\x00\n"])
def test_error_for_a_binary_csv(
    tmp_path: Path, garbage: bytes, capsys: pytest.CaptureFixture[str]
) -> None:
    run = write_run(tmp_path, "binary_run", SEED0)
    with (run / "scores.csv").open("ab") as f:
        f.write(garbage)
    with pytest.raises(ReportError, match=r"scores\.csv: ") as info:
        find_runs([tmp_path])
    assert str(run / "scores.csv") in str(info.value)
    assert main([str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert "UnicodeDecodeError" not in capsys.readouterr().err


def test_error_for_an_empty_csv_and_a_config_without_game(tmp_path: Path) -> None:
    run = write_run(tmp_path, "r", SEED0)
    (run / "scores.csv").write_text("")
    with pytest.raises(ReportError, match="found an empty file"):
        load_run(run)
    run = write_run(tmp_path, "s", SEED0)
    (run / "config.yaml").write_text("seed: 0\nalgo:\n  label: A3C\n")
    with pytest.raises(ReportError, match=r"config.yaml: missing key 'game'"):
        load_run(run)


def test_paper_figures_pick_their_methods(tmp_path: Path) -> None:
    write_run(tmp_path, "a", SEED0, algo=("a3c", "A3C"))
    write_run(tmp_path, "b", SEED0)
    write_run(tmp_path, "c", SEED0, pretrain=("sl", "[SL]"))
    figures = paper_figures(compute_curves(find_runs([tmp_path])))
    assert {k: [c.method for c in v[1]] for k, v in figures.items()} == {
        "fig1_baselines": ["A3C", "A3CTB+SIL"],
        "fig2_pretrain_all": ["A3CTB+SIL", "[SL]"],
    }
    outputs = build_report([tmp_path], tmp_path / "out")
    assert [p.name for p in outputs.figures] == [
        "curves.png",
        "fig1_baselines.png",
        "fig2_pretrain_all.png",
    ]


def sweep_jobs(sweep: str, *command_line: str) -> list[tuple[str, int, bool]]:
    """(method, seed, load_demos) of every job of ``-m +exp=mspacman +sweep=<sweep> ...``.

    Expands the sweep as Hydra's basic sweeper does (its params, then the command line, which
    wins for a key it repeats) and composes each job's config.
    """
    base = ["+exp=mspacman", f"+sweep={sweep}"]
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        params = compose("config", overrides=base, return_hydra_config=True).hydra.sweeper.params
        arguments = [f"{k}={v}" for k, v in params.items()] + list(command_line)
        (batch,) = BasicSweeper.split_arguments(
            OverridesParser.create().parse_overrides(arguments), None
        )
        jobs = []
        for job in batch:
            cfg = compose("config", overrides=base + job)
            label = method_label(
                cfg.algo.label, cfg.pretrain.name, cfg.pretrain.label, cfg.transfer.name
            )
            jobs.append((label, cfg.seed, bool(cfg.algo.sil.get("load_demos", False))))
    return jobs


@pytest.mark.parametrize("sweep", list(PAPER_FIGURES))
def test_sweeps_compose_to_the_papers_figures(sweep: str) -> None:
    methods = PAPER_FIGURES[sweep][1]
    if sweep != "fig1_baselines":  # the A3CTB+SIL baseline comes from fig1_baselines
        methods = tuple(m for m in methods if m != "A3CTB+SIL")
    # seed=0 from the command line keeps the test short; the sweep's own seeds come next
    jobs = sweep_jobs(sweep, "seed=0")
    assert sorted(m for m, _, _ in jobs) == sorted(methods)
    # demonstrations go into the SIL memory exactly when the network was pre-trained
    assert all(load == (sweep != "fig1_baselines") for _, _, load in jobs)


def test_sweep_seeds_and_budget_from_the_command_line() -> None:
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        for sweep in PAPER_FIGURES:
            hydra_cfg = compose(
                "config", overrides=["+exp=mspacman", f"+sweep={sweep}"], return_hydra_config=True
            ).hydra
            assert hydra_cfg.sweeper.params.seed == "0,1,2"  # three trials, as the paper
        cfg = compose(
            "config", overrides=["+exp=mspacman", "+sweep=fig1_baselines", "total_steps=1000"]
        )
    assert cfg.total_steps == 1000
    jobs = sweep_jobs("fig1_baselines", "seed=0,1", "algo=a3c")
    assert sorted(jobs) == [("A3C", 0, False), ("A3C", 1, False)]


def test_per_game_figures_and_the_testing_protocol(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    write_run(sweep, "pong", SEED0, game="Pong")
    write_run(sweep, "pacman", SEED0, game="MsPacman")
    for name in ("pong", "pacman"):  # what train.py writes: the testing settings
        with open(sweep / name / "config.yaml", "a") as f:
            f.write("eval:\n  steps: 25000\n  num_envs: 1\n")
    assert protocol_of([sweep / "pong", sweep / "pacman"]) == (
        "testing: 25,000-step tests on 1 env"
    )
    outputs = build_report([sweep], tmp_path / "out", per_game=True)
    names = [p.name for p in outputs.figures]
    assert names == ["curves.png", "curves_MsPacman.png", "curves_Pong.png"]


def write_training_log(run: Path, name: str, points: list[tuple[int, float]]) -> None:
    path = run / "logs" / "train" / "scalars" / f"{name}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{s},{v}\n" for s, v in points))


def test_report_draws_each_runs_speed_and_sil_share(tmp_path: Path, two_seeds: Path) -> None:
    fast, slow = sorted(two_seeds.iterdir())
    write_training_log(fast, "train/steps_per_s", [(10, 300.0), (20, 310.0)])
    write_training_log(fast, "sil/sample_ratio", [(10, 1.5), (20, 1.4)])
    write_training_log(slow, "train/steps_per_s", [(10, 90.0), (20, 80.0), (30, 85.0)])
    outputs = build_report([two_seeds], tmp_path / "out")
    assert tmp_path / "out" / "training.png" in outputs.figures

    fig = plot_training_log([RunDir(fast), RunDir(slow)])
    speed, ratio = fig.axes
    assert speed.get_title() == "agent steps/s" and ratio.get_title() == "SIL:A3C samples"
    assert [line.get_label() for line in speed.lines] == [fast.name, slow.name]
    np.testing.assert_allclose(speed.lines[1].get_ydata(), [90.0, 80.0, 85.0])
    (line,) = ratio.lines  # the slow run has no SIL log: no line, no error
    np.testing.assert_allclose(line.get_xdata(), [10, 20])
    np.testing.assert_allclose(line.get_ydata(), [1.5, 1.4])


def test_no_training_log_no_training_figure(tmp_path: Path, two_seeds: Path) -> None:
    assert plot_training_log(RunDir(p) for p in two_seeds.iterdir()) is None
    outputs = build_report([two_seeds], tmp_path / "out")
    assert not (tmp_path / "out" / "training.png").exists()
    assert all(p.name != "training.png" for p in outputs.figures)
