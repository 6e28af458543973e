"""Published pre-trained networks: the weights-only file and its manifest, the checks made
before a run starts from one, short names for ``pretrain.checkpoint``, ``play`` and
``inspect``, and the results page's rows."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
import torch
import yaml
from hydra import compose, initialize_config_dir

from torchrl_saev.artefacts.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from torchrl_saev.artefacts.checkpoint_digest import DIGEST_KEY, content_digest, save_with_digest
from torchrl_saev.artefacts.provenance import record_network, record_start
from torchrl_saev.artefacts.run_dir import RunDir
from torchrl_saev.cli.checkpoint_network import checkpoint_file, load_checkpoint_network
from torchrl_saev.envs.games import resolve_game
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.models.decoder import make_decoder
from torchrl_saev.pretraining import published
from torchrl_saev.pretraining.cache import given_checkpoint_problem
from torchrl_saev.reporting import results_page
from torchrl_saev.reporting.published_networks import made_by, network_cell, networks_table
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.settings.checks import checkpoint_setting_problem

CONF = str(Path(__file__).resolve().parent.parent / "conf")
PONG = resolve_game("Pong")
LEARNER = ReturnSpace(gamma=0.99, transformed=True, clip_rewards=False)
KEY = {"game": PONG, "seed": 0, "pretrain": {"name": "sl_v"}}


def finished_pretraining(run_dir: Path, *, update: int = 50, space: ReturnSpace = LEARNER):
    """A run directory whose ``pretrain/last.pt`` is a finished [SL+V+AE] pre-training of
    Pong as the loop writes it (decoder and Adam state included)."""
    torch.manual_seed(0)
    modules = make_a3c_modules(6, 88, 4)
    decoder = make_decoder(modules)
    params = [*modules.network.parameters(), *decoder.parameters()]
    optimizer = torch.optim.Adam(params)
    modules.network(torch.zeros(1, 4, 88, 88, dtype=torch.uint8))[0].sum().backward()
    optimizer.step()
    state = {
        "network": modules.network.state_dict(),
        "decoder": decoder.module.state_dict(),
        "optimizer": optimizer.state_dict(),
        "update": update,
        "rng": torch.get_rng_state(),
        "logger": None,
        "config": {"game": "Pong", "pretrain": {"label": "[SL+V+AE]"}},
        "key": KEY,
        "game": PONG,
        "num_actions": 6,
        "input_size": 88,
        "frame_stack": 4,
        "pretrain": {
            "name": "sl_v_ae",
            "label": "[SL+V+AE]",
            "policy_trained": True,
            "value_trained": True,
            "updates": 50,
        },
        "return_space": space.to_dict(),
        "wall_time": 123.4,
        "history": {"train": {}},
    }
    save_with_digest(state, RunDir(run_dir).pretrain_checkpoint)
    return state


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """The published networks' folder, named by ``$TORCHRL_SAEV_PRETRAINED``, with one
    network ``Pong_sl_v_ae_s0``; yields it and its source checkpoint."""
    pub = tmp_path / "pretrained"
    monkeypatch.setenv(published.PUBLISHED_ENV, str(pub))
    source = finished_pretraining(tmp_path / "run")
    made = {"accuracy": 0.5, "command": "python -m torchrl_saev.pretrain game=Pong"}
    published.publish(RunDir(tmp_path / "run").pretrain_checkpoint, pub, "Pong_sl_v_ae_s0", made)
    return pub, source


def test_a_published_network_is_the_network_alone_with_its_manifest_entry(folder):
    pub, source = folder
    file = pub / "Pong_sl_v_ae_s0.pt"
    stored = load_checkpoint(file)
    # no decoder, optimizer, RNG, history; the digest of what it keeps
    assert set(stored) == {*published.KEPT, DIGEST_KEY}
    assert stored[DIGEST_KEY] == content_digest({k: source[k] for k in published.KEPT})
    assert stored["network"].keys() == source["network"].keys()
    for name, tensor in source["network"].items():
        assert torch.equal(stored["network"][name], tensor), name
    entry = yaml.safe_load((pub / "manifest.yaml").read_text())["Pong_sl_v_ae_s0"]
    assert entry["sha256"] == hashlib.sha256(file.read_bytes()).hexdigest()
    assert entry["size_bytes"] == file.stat().st_size
    assert entry[DIGEST_KEY] == stored[DIGEST_KEY]
    # the cache file name's digest of the same key
    assert (
        entry["cache_key"]
        == hashlib.sha256(json.dumps(KEY, sort_keys=True).encode()).hexdigest()[:16]
    )
    assert entry["game"] == PONG and entry["variant"] == "[SL+V+AE]" and entry["updates"] == 50
    assert entry["return_space"] == LEARNER.to_dict() and entry["wall_time_s"] == 123
    assert entry["accuracy"] == 0.5 and entry["command"].startswith("python -m")
    # the decoder and Adam's moments are more than half the pre-training's checkpoint
    assert file.stat().st_size < 0.5 * (pub.parent / "run/pretrain/last.pt").stat().st_size


def test_an_unfinished_pretraining_is_not_published(tmp_path):
    finished_pretraining(tmp_path / "run", update=20)
    with pytest.raises(CheckpointError, match="20 of its 50 updates done"):
        published.publish(RunDir(tmp_path / "run").pretrain_checkpoint, tmp_path / "p", "x", {})
    assert not (tmp_path / "p" / "manifest.yaml").exists()


def test_a_short_name_resolves_and_an_unknown_one_lists_the_published(folder, tmp_path):
    pub, _ = folder
    assert published.resolve("Pong_sl_v_ae_s0") == pub / "Pong_sl_v_ae_s0.pt"
    assert published.resolve(tmp_path / "run") == tmp_path / "run"  # an existing path
    assert published.resolve("Pong_sl_s0") == Path("Pong_sl_s0")
    assert published.missing_message("Pong_sl_s0").endswith("(published: Pong_sl_v_ae_s0)")
    assert checkpoint_file("Pong_sl_v_ae_s0") == pub / "Pong_sl_v_ae_s0.pt"
    loaded = load_checkpoint_network("Pong_sl_v_ae_s0")
    assert loaded.game == PONG and loaded.label == "[SL+V+AE] 50 updates"
    with pytest.raises(CheckpointError, match=r"Pong_sl_s0: no run directory, no such file"):
        checkpoint_file("Pong_sl_s0")


def test_a_changed_copy_is_refused_naming_the_file_and_the_manifest(folder):
    pub, source = folder
    file = pub / "Pong_sl_v_ae_s0.pt"
    assert given_checkpoint_problem(file, PONG, 88, 4, LEARNER) is None
    state = load_checkpoint(file)
    state["network"]["fc2.bias"] += 1.0
    save_checkpoint(state, file)
    problem = given_checkpoint_problem(file, PONG, 88, 4, LEARNER)
    listed = yaml.safe_load((pub / "manifest.yaml").read_text())["Pong_sl_v_ae_s0"]["sha256"]
    assert problem == (
        f"has sha256 {published.sha256_file(file)[:16]}..., {pub / 'manifest.yaml'} lists "
        f"{listed[:16]}... for Pong_sl_v_ae_s0 (a changed or torn copy: fetch the file again)"
    )
    with pytest.raises(CheckpointError, match=rf"^{file} has sha256"):
        load_checkpoint_network("Pong_sl_v_ae_s0")


@pytest.mark.parametrize(
    ("game", "size", "space", "expected"),
    [
        ("MsPacman", 88, LEARNER, "was pre-trained on 'Pong', not 'MsPacman'"),
        ("Pong", 84, LEARNER, "was pre-trained on 88x88 inputs, this run's are 84x84"),
        (
            "Pong",
            88,
            ReturnSpace(gamma=0.99, transformed=False, clip_rewards=True),
            "has a value head trained on raw rewards, h-transformed returns, gamma 0.99, this "
            "run's learner uses clipped rewards, plain returns, gamma 0.99",
        ),
    ],
)
def test_a_network_that_does_not_fit_the_run_names_what_differs(
    folder, game, size, space, expected
):
    pub, _ = folder
    problem = given_checkpoint_problem(
        pub / "Pong_sl_v_ae_s0.pt", resolve_game(game), size, 4, space
    )
    assert problem == expected


def hydra_config(tmp_path, *overrides: str):
    with initialize_config_dir(config_dir=CONF, version_base=None):
        return compose(config_name="config", overrides=[f"run_dir={tmp_path}/r", *overrides])


def test_the_settings_check_refuses_a_network_before_any_work(folder, tmp_path):
    pub, _ = folder
    name = "pretrain.checkpoint=Pong_sl_v_ae_s0"
    ok = hydra_config(tmp_path, "game=Pong", "algo=a3ctb_sil", "pretrain=sl_v_ae", name)
    assert ReturnSpace.of_settings(ok.loss, ok.algo) == LEARNER
    assert checkpoint_setting_problem(ok) is None
    plain = hydra_config(tmp_path, "game=Pong", "algo=a3c_sil", "pretrain=sl_v_ae", name)
    problem = checkpoint_setting_problem(plain)
    assert problem.startswith(f"pretrain.checkpoint={pub / 'Pong_sl_v_ae_s0.pt'} has a value head")
    other = hydra_config(tmp_path, "game=MsPacman", "pretrain=sl_v_ae", name)
    assert "was pre-trained on 'Pong', not 'MsPacman'" in checkpoint_setting_problem(other)
    missing = hydra_config(tmp_path, "game=Pong", "pretrain=sl_v_ae", "pretrain.checkpoint=nope")
    assert checkpoint_setting_problem(missing) == (
        "pretrain.checkpoint=nope: no such file, nor a published network "
        "(published: Pong_sl_v_ae_s0)"
    )


def test_provenance_records_the_network_and_the_runs_table_names_it(folder, tmp_path):
    pub, _ = folder
    record = tmp_path / "provenance.yaml"
    record_start(record)
    record_network(record, published.network_record(pub / "Pong_sl_v_ae_s0.pt"))
    (start,) = yaml.safe_load(record.read_text())
    assert start["network"]["sha256"] == published.sha256_file(pub / "Pong_sl_v_ae_s0.pt")
    assert network_cell(start, pretrained=True) == "`Pong_sl_v_ae_s0`"
    own = {"network": {"file": "/c/Pong_sl_v_ae_0123.pt", "sha256": "ab" * 32, "published": None}}
    assert network_cell(own, pretrained=True) == "Pong_sl_v_ae_0123.pt (abababababab)"
    assert network_cell({}, pretrained=False) == "none"
    assert network_cell({}, pretrained=True).startswith("not recorded")


def test_publish_reads_the_pretraining_record_or_asks_for_it(tmp_path):
    with pytest.raises(ValueError, match="command, commit, machine: give --command --commit"):
        made_by(tmp_path, {"command": None, "commit": None, "machine": None})
    assert made_by(tmp_path, {"command": "c", "commit": "abc", "machine": "m"}) == {
        "command": "c",
        "commit": "abc",
        "machine": "m",
    }
    record_start(tmp_path / "provenance.yaml")
    made = made_by(tmp_path, {"command": None, "commit": "given", "machine": None})
    assert made["commit"] == "given" and made["machine"].split(" cores, ")[0].isdigit()


def test_the_page_lists_the_published_networks(folder, tmp_path):
    pub, _ = folder
    published.update_entry(pub, "Pong_sl_v_ae_s0", {"step0_score": -20.5, "step0_games": 4})
    header, rule, row = networks_table(tmp_path)
    assert header.split(" | ")[:4] == ["| name", "game", "pre-training", "updates"]
    cells = [c.strip() for c in row.strip("|").split("|")]
    sha = published.sha256_file(pub / "Pong_sl_v_ae_s0.pt")
    assert cells[:6] == ["`Pong_sl_v_ae_s0`", PONG, "[SL+V+AE]", "50", "0.5", "-20.5 (4)"]
    assert cells[7:10] == ["`pretrained/Pong_sl_v_ae_s0.pt`", cells[8], f"`{sha}`"]


def test_a_pretraining_csv_of_an_older_header_gains_the_new_columns(tmp_path):
    path = tmp_path / "pretrain.csv"
    path.write_text("game,pretraining,updates\nMsPacman,[SL],50000\n")
    row = {k: "x" for k in results_page.PRETRAIN_HEADER}
    results_page._append_csv(path, results_page.PRETRAIN_HEADER, row)
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(results_page.PRETRAIN_HEADER)
    assert lines[1] == "MsPacman,[SL],50000" + "," * (len(results_page.PRETRAIN_HEADER) - 3)
    assert lines[2] == ",".join(["x"] * len(results_page.PRETRAIN_HEADER))


def test_the_publish_command_takes_the_record_from_its_options(tmp_path, capsys):
    finished_pretraining(tmp_path / "run")
    argv = ["publish", str(tmp_path / "run"), "--name", "Pong_x_s0", "--into", str(tmp_path)]
    given = ["--command", "python -m torchrl_saev.pretrain", "--commit", "abc", "--machine", "m"]
    assert results_page.main([*argv, *given, "--test-steps", "5"]) == 0
    entry = published.read_manifest(tmp_path / "pretrained")["Pong_x_s0"]
    assert (entry["command"], entry["commit"], entry["machine"]) == (given[1], "abc", "m")
    assert entry["step0_test"] == "5 agent steps, 1 env, seed 10000"
    assert entry["step0_games"] == 0  # no Pong game ends in 5 steps: the running score
    assert "Pong_x_s0:" in capsys.readouterr().out
