"""``+sweep=evidence`` composes to the study docs/results.md reports: the prefix of the
paper's runs (1M steps at the paper's learning rate), and the methods it compares."""

from __future__ import annotations

from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from torchrl_saev.reporting.runs import method_label

CONF = Path(__file__).resolve().parents[1] / "conf"


def sweep_jobs(*command_line: str) -> list:
    """Each job's composed config, in the order Hydra's basic sweeper runs them."""
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        base = ["+sweep=evidence"]
        params = compose("config", overrides=base, return_hydra_config=True).hydra.sweeper.params
        arguments = [f"{k}={v}" for k, v in params.items()] + list(command_line)
        (batch,) = BasicSweeper.split_arguments(
            OverridesParser.create().parse_overrides(arguments), None
        )
        return [compose("config", overrides=base + job) for job in batch]


def label(cfg) -> str:
    return method_label(
        cfg.algo.label,
        cfg.pretrain.name,
        cfg.pretrain.label,
        cfg.transfer.name,
        bool(cfg.algo.sil.load_demos),
    )


def test_the_evidence_sweep_is_the_issues_study_mspacman_first():
    jobs = sweep_jobs()
    assert [(c.game, label(c)) for c in jobs] == [
        (game, method)
        for game in ("MsPacman", "Pong")
        for method in ("A3CTB+SIL", "[SL+V]", "A3CTB+SIL, demos in D", "[SL+V+AE]")
    ]
    for cfg in jobs:
        assert cfg.algo.name == "a3ctb_sil" and cfg.seed == 0
        assert cfg.total_steps == 1_000_000
        # the paper's learning rate at every step of the prefix: annealed over 50M
        assert cfg.optim.anneal_steps == 50_000_000 and cfg.optim.lr == 7e-4
        assert (cfg.eval.interval, cfg.eval.steps, cfg.eval.num_envs) == (100_000, 25_000, 1)
        assert cfg.resume == "auto"
        if cfg.pretrain.name != "none":
            assert cfg.pretrain.updates == 50_000 and cfg.transfer.mode == "all"
    # the paper's Pong eps follows the game
    assert {c.game: c.optim.eps for c in jobs} == {"MsPacman": 1e-5, "Pong": 1e-4}


def test_the_optional_methods_compose():
    jobs = sweep_jobs("game=MsPacman", "+method=sl_all,sl_v_ae_no_fc", "total_steps=2_000_000")
    assert [label(c) for c in jobs] == ["[SL]", "[SL+V+AE] no fc"]
    assert [c.total_steps for c in jobs] == [2_000_000, 2_000_000]
    assert jobs[1].transfer.mode == "no_fc" and jobs[1].algo.sil.load_demos


def test_the_authors_code_method_changes_the_four_differences_only():
    (paper,) = sweep_jobs("game=MsPacman", "+method=sl_v_all")
    (code,) = sweep_jobs("game=MsPacman", "+method=sl_v_code_all")
    assert label(code) == "[SL+V], the authors' code"
    assert (code.pretrain.name, code.pretrain.value_weight, code.pretrain.value_loss) == (
        "sl_v_code",
        0.01,
        "overestimate",
    )
    sil = code.algo.sil
    assert (sil.value_coeff, sil.minibatches, sil.min_count) == (0.01, 1, 64)
    assert code.loss.reward_shift == 1.89
    # everything else is the paper's [SL+V] run (plain: the schema's nodes keep their keys)
    paper, code = (OmegaConf.to_container(cfg) for cfg in (paper, code))
    for cfg in (paper, code):
        for key in ("value_coeff", "minibatches", "min_count"):
            cfg["algo"]["sil"].pop(key)
        cfg["loss"].pop("reward_shift")
        cfg.pop("pretrain")
    assert paper == code
