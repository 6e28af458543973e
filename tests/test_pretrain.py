"""Pre-training on the shared MsPacman demonstrations through the function API.

The demonstrations are read from ``$TORCHRL_SAEV_DEMO_ROOT`` (default
``/work/shared/atari_human_demo``); their decoded memory map goes to a temp folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import open_dict

from torchrl_saev.artefacts.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from torchrl_saev.artefacts.checkpoint_digest import DIGEST_KEY, content_digest, save_with_digest
from torchrl_saev.data import AtariHumanDemos
from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.pretrain import pretrain_job
from torchrl_saev.pretraining import cache as pt_cache
from torchrl_saev.pretraining import loop as pt_loop
from torchrl_saev.pretraining.cache import cache_path, run_pretraining
from torchrl_saev.pretraining.data import build_data, make_sampler
from torchrl_saev.pretraining.loop import (
    build_pretrainer,
    evaluate,
    pretrain,
    pretrain_info,
    update_step,
)
from torchrl_saev.pretraining.transfer import load_pretrained

CONF = str(Path(__file__).resolve().parent.parent / "conf")
DEMO_ROOT = Path(os.environ.get("TORCHRL_SAEV_DEMO_ROOT", "/work/shared/atari_human_demo"))
EPISODE = 5  # MsPacman's shortest demonstration: 1,057 states

pytestmark = pytest.mark.skipif(
    not (DEMO_ROOT / "MsPacmanNoFrameskip_v4" / "demo.db").is_file(),
    reason=f"no MsPacman demonstrations under {DEMO_ROOT}",
)


@pytest.fixture(autouse=True)
def one_thread(tmp_path_factory, monkeypatch):
    torch.set_num_threads(1)
    monkeypatch.setenv("TORCHRL_SAEV_DEMO_CACHE", str(tmp_path_factory.getbasetemp() / "memmap"))


def hydra_config(tmp_path, *overrides: str):
    base = [
        "game=MsPacman",
        f"run_dir={tmp_path}/run",
        f"pretrain.cache_dir={tmp_path}/cache",
        f"demos.root={DEMO_ROOT}",
        "demos.download=false",
        f"demos.episodes=[{EPISODE}]",
        "logger.backend=csv",
    ]
    with initialize_config_dir(config_dir=CONF, version_base=None):
        return compose(config_name="config", overrides=[*base, *overrides])


def config(tmp_path, *overrides: str):
    """The pre-training job of the test config with ``overrides``."""
    return pretrain_job(hydra_config(tmp_path, *overrides))


def test_pretraining_lowers_loss_and_beats_the_majority_action(tmp_path):
    """300 updates of 32 at 88x88 on 256 real states (~37 passes): the network fits them.

    On the whole episode, 300 updates only learn the action frequencies (NOOP is
    about 2/3 of MsPacman's human actions), hence the small training set.
    """
    cfg = config(tmp_path, "pretrain=sl", "pretrain.updates=300")
    torch.manual_seed(0)
    data = build_data(cfg)
    train = data.train[torch.randperm(len(data.train))[:256]]
    majority = train["action"].bincount().max().item() / len(train)
    trainer = build_pretrainer(cfg, data.num_actions)
    before = evaluate(trainer, train)
    sampler = make_sampler(train, 32)
    for _ in range(300):
        update_step(trainer, sampler.sample())
    after = evaluate(trainer, train)
    assert after["loss_supervised"] < 0.5 * before["loss_supervised"]
    assert after["accuracy"] > majority + 0.1, (after["accuracy"], majority)


def test_run_pretraining_checkpoints_caches_and_transfers(tmp_path, monkeypatch):
    cfg = config(
        tmp_path,
        "pretrain=sl_v_ae",
        "pretrain.updates=4",
        "pretrain.log_interval=2",
        f"pretrain.holdout_episodes=[{EPISODE}]",
        f"demos.episodes=[4,{EPISODE}]",
        "pretrain.eval_interval=2",
    )
    path = run_pretraining(cfg)
    assert path.parent == tmp_path / "cache" and path.name.startswith("MsPacman_sl_v_ae_")
    state = load_checkpoint(path)
    assert state["update"] == 4 and state["game"] == "MsPacman" and state["num_actions"] == 9
    assert state["input_size"] == 88
    assert state["pretrain"]["value_trained"] and state["pretrain"]["policy_trained"]
    assert state["config"]["pretrain"]["name"] == "sl_v_ae"
    assert set(state["decoder"]) >= {"fc.weight", "deconv3.bias"}
    # the run's own checkpoint keeps what resuming needs; both carry their content's digest
    last = load_checkpoint(tmp_path / "run" / "pretrain" / "last.pt")
    assert last["optimizer"]["state"] and last["update"] == 4
    for saved in (state, last):
        assert saved[DIGEST_KEY] == content_digest(saved)
    assert state[DIGEST_KEY] != last[DIGEST_KEY]  # the cache keeps less
    scalars = tmp_path / "run" / "logs" / "pretrain" / "scalars"
    logged = (scalars / "train" / "loss_reconstruction.csv").read_text().split()
    assert len(logged) == 2
    assert (scalars / "holdout" / "accuracy.csv").is_file()
    # the figure's values are the logged ones, kept in the checkpoint
    history = last["history"]
    assert [u for u, _ in history["train/loss_reconstruction"]] == [2, 4]
    for (update, value), line in zip(history["train/loss_reconstruction"], logged, strict=True):
        assert line.split(",")[0] == str(update)
        assert value == pytest.approx(float(line.split(",")[1]))
    assert [u for u, _ in history["holdout/accuracy"]] == [2, 4]
    curves = tmp_path / "run" / "pretrain" / "curves.png"
    assert curves.read_bytes()[:4] == b"\x89PNG"
    # a second run of the same configuration reuses the cache without training
    monkeypatch.setattr(pt_cache, "pretrain", lambda job: pytest.fail("pre-trained again"))
    assert run_pretraining(cfg) == path
    modules = make_a3c_modules(9)
    assert load_pretrained(modules, path, "all") == ["conv1", "conv2", "conv3", "fc1", "fc2", "fc3"]
    assert torch.equal(modules.network.fc3.weight, state["network"]["fc3.weight"])


def test_interrupted_run_resumes_to_the_same_weights(tmp_path, monkeypatch):
    overrides = (
        "pretrain=sl_v",
        "pretrain.updates=6",
        "pretrain.checkpoint_interval=3",
        "pretrain.log_interval=1",
    )
    straight = load_checkpoint(pretrain(config(tmp_path / "a", *overrides)))
    cfg = config(tmp_path / "b", *overrides)
    calls = {"n": 0}
    real_step = pt_loop.update_step

    def crash_at_five(trainer, batch):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        return real_step(trainer, batch)

    monkeypatch.setattr(pt_loop, "update_step", crash_at_five)
    with pytest.raises(KeyboardInterrupt):
        pretrain(cfg)
    assert load_checkpoint(cfg.progress_path)["update"] == 3
    monkeypatch.setattr(pt_loop, "update_step", real_step)
    resumed = load_checkpoint(pretrain(cfg))
    assert resumed["update"] == 6
    for key, value in straight["network"].items():
        assert torch.equal(value, resumed["network"][key]), key
    # the curves hold each update once: 1-3 from before the crash, 4-6 after the resume
    assert resumed["history"]["train/loss"] == straight["history"]["train/loss"]
    assert [u for u, _ in resumed["history"]["train/loss"]] == [1, 2, 3, 4, 5, 6]
    # another configuration must not continue this run's checkpoint
    with pytest.raises(ValueError, match="another pre-training configuration"):
        pretrain(config(tmp_path / "b", *overrides, "pretrain.lr=1e-3"))


def test_cache_key_covers_what_changes_the_weights(tmp_path):
    name = cache_path(config(tmp_path, "pretrain=sl_v")).name
    same = [
        "pretrain.log_interval=7",
        "pretrain.eval_interval=9",
        "pretrain.checkpoint_interval=5",
        f"pretrain.cache_dir={tmp_path}/other",
        "run_dir=/elsewhere",
    ]
    for override in same:
        assert cache_path(config(tmp_path, "pretrain=sl_v", override)).name == name, override
    other = [
        "seed=1",
        "pretrain.value_weight=0.5",
        "demos.episodes=[4]",
        "algo=a3c",
        "env.input_size=84",
        "pretrain.holdout_episodes=[5]",
        "loss.gamma=0.9",
    ]
    for override in other:
        assert cache_path(config(tmp_path, "pretrain=sl_v", override)).name != name, override
    # [SL] does not train the value head, so the learner's return space does not matter
    assert cache_path(config(tmp_path, "pretrain=sl", "algo=a3c")) == cache_path(
        config(tmp_path, "pretrain=sl")
    )


def without_reduction(cfg):
    """``cfg``'s job as stored by versions without ``pretrain.reconstruction_reduction``."""
    cfg = cfg.copy()
    with open_dict(cfg):
        del cfg.pretrain.reconstruction_reduction
    return pretrain_job(cfg)


def test_reconstruction_reduction_is_hashed_only_with_reconstruction(tmp_path):
    for variant in ("sl", "sl_v"):
        raw = hydra_config(tmp_path, f"pretrain={variant}")
        # the caches of earlier versions stay valid, whichever reduction is set
        assert cache_path(pretrain_job(raw)) == cache_path(without_reduction(raw)), variant
        summed = config(tmp_path, f"pretrain={variant}", "pretrain.reconstruction_reduction=sum")
        assert cache_path(summed) == cache_path(pretrain_job(raw)), variant
    for variant in ("sl_v_ae", "ae"):
        raw = hydra_config(tmp_path, f"pretrain={variant}")
        summed = config(tmp_path, f"pretrain={variant}", "pretrain.reconstruction_reduction=sum")
        assert cache_path(summed) != cache_path(pretrain_job(raw)), variant
        assert cache_path(without_reduction(raw)) != cache_path(pretrain_job(raw)), variant
    # a run stored before the option existed resumes with the sum it was trained with
    old = without_reduction(hydra_config(tmp_path, "pretrain=ae"))
    assert build_pretrainer(old, num_actions=9).loss.reconstruction_reduction == "sum"
    new = config(tmp_path, "pretrain=ae")
    assert build_pretrainer(new, num_actions=9).loss.reconstruction_reduction == "mean"


def test_the_authors_value_loss_is_an_option_hashed_only_when_set(tmp_path):
    paper = config(tmp_path, "pretrain=sl_v")
    code = config(tmp_path, "pretrain=sl_v_code")
    assert (code.settings.value_weight, code.settings.value_loss) == (0.01, "overestimate")
    loss = build_pretrainer(code, num_actions=9).loss
    assert loss.value_loss == "overestimate"
    assert float(loss.value_coeff) == pytest.approx(0.01)
    assert build_pretrainer(paper, num_actions=9).loss.value_loss == "squared"
    assert "value_loss" not in paper.settings.hashed()  # earlier caches stay valid
    weighted = config(tmp_path, "pretrain=sl_v", "pretrain.value_weight=0.01")
    assert cache_path(code) != cache_path(weighted)
    # [SL] has no value term: the option changes nothing it trains
    assert cache_path(config(tmp_path, "pretrain=sl", "pretrain.value_loss=overestimate")) == (
        cache_path(config(tmp_path, "pretrain=sl"))
    )
    ae_code = config(tmp_path, "pretrain=sl_v_ae_code").settings
    assert (ae_code.value_weight, ae_code.value_loss) == (0.005, "overestimate")


def test_default_cache_keys_are_those_of_earlier_versions(tmp_path):
    """Cache files written before the pre-training package are still found: the names
    below were computed by the earlier ``torchrl_saev.pretrain.cache_path``."""
    expected = {
        ("Pong", "a3ctb", "sl_v_ae"): "Pong_sl_v_ae_886e7b20d05dd562.pt",
        ("Pong", "a3c", "sl_v"): "Pong_sl_v_44d71245e4f0483f.pt",
        ("MsPacman", "a3ctb_sil", "sl"): "MsPacman_sl_eb470070b14cd419.pt",
    }
    for (game, algo, variant), name in expected.items():
        job = pretrain_job(
            compose_default(f"game={game}", f"algo={algo}", f"pretrain={variant}", "run_dir=/x")
        )
        assert cache_path(job).name == name, (game, algo, variant)


def compose_default(*overrides: str):
    with initialize_config_dir(config_dir=CONF, version_base=None):
        return compose(config_name="config", overrides=list(overrides))


def test_returns_are_in_the_learners_space(tmp_path):
    demos = AtariHumanDemos("MsPacman", root=DEMO_ROOT, episodes=[EPISODE])
    rows = demos.data
    h = paper_value_transform()
    tb = demos.returns(config(tmp_path, "pretrain=sl_v", "algo=a3ctb").return_space)
    clipped = demos.returns(config(tmp_path, "pretrain=sl_v", "algo=a3c").return_space)
    # consecutive decision rows inside one life: the backup of each space
    t = ((rows["mask"][:-1] & rows["mask"][1:]) & ~rows["terminated"][:-1, 0]).nonzero()[:, 0]
    reward = rows["reward"][t]
    assert reward.abs().max() > 1  # raw MsPacman points, so clipping matters
    torch.testing.assert_close(
        h.inverse(tb[t]), reward + 0.99 * h.inverse(tb[t + 1]), rtol=1e-4, atol=1e-3
    )
    torch.testing.assert_close(clipped[t], reward.sign() + 0.99 * clipped[t + 1])


def fake_cache(cfg, **changes) -> dict:
    """A cache entry as run_pretraining stores it for ``cfg``, without pre-training."""
    state = {
        "network": make_a3c_modules(9, 88, 4).network.state_dict(),
        "decoder": None,
        "update": 1,
        "config": {},
        "key": cfg.key(),
        "game": "MsPacman",
        "num_actions": 9,
        "input_size": 88,
        "frame_stack": 4,
        "pretrain": pretrain_info(cfg),
    }
    state.update(changes)
    return {k: v for k, v in state.items() if v is not ...}


def _truncated(path, cfg):
    save_checkpoint(fake_cache(cfg), path)
    path.write_bytes(path.read_bytes()[:1000])


def _edited(path, cfg):
    save_with_digest(fake_cache(cfg), path)
    state = load_checkpoint(path)
    state["network"]["fc2.bias"][0] += 1.0
    save_checkpoint(state, path)  # with the digest of the content before the edit


def _garbage(path, cfg):
    path.write_bytes(b"not a checkpoint at all")


def _foreign_key(path, cfg):
    save_checkpoint(fake_cache(cfg, key={**cfg.key(), "seed": 99}), path)


def _no_network(path, cfg):
    save_checkpoint(fake_cache(cfg, network=...), path)


def _other_game(path, cfg):
    save_checkpoint(fake_cache(cfg, game="Pong"), path)


def _other_shapes(path, cfg):
    save_checkpoint(fake_cache(cfg, network=make_a3c_modules(6, 88, 4).network.state_dict()), path)


BAD_CACHE = {
    "truncated": (_truncated, "cannot be read"),
    "garbage": (_garbage, "cannot be read"),
    "edited": (_edited, r"records the content sha256 [0-9a-f]{16}\.\.\., its content hashes to"),
    "foreign key": (_foreign_key, r"is another configuration's \(seed: 99 != 0\)"),
    "no network": (_no_network, "has no 'network' weights"),
    "other game": (_other_game, "was pre-trained on 'Pong', not 'MsPacman'"),
    "other shapes": (
        _other_shapes,
        r"has network layer 'fc2.weight' \(6, 512\), expected \(9, 512\)",
    ),
}


def stub_pretraining(monkeypatch, cfg) -> list:
    """Replaces the pre-training by one that writes a valid run checkpoint at once."""
    calls = []

    def fake_pretrain(cfg):
        calls.append(cfg)
        path = Path(cfg.run_dir) / "pretrain" / "last.pt"
        save_checkpoint({**fake_cache(cfg), "optimizer": {}, "rng": None, "logger": None}, path)
        return path

    monkeypatch.setattr(pt_cache, "pretrain", fake_pretrain)
    return calls


@pytest.mark.parametrize("case", list(BAD_CACHE))
def test_a_bad_cache_entry_is_made_again(case, tmp_path, monkeypatch):
    damage, reason = BAD_CACHE[case]
    cfg = config(tmp_path, "pretrain=sl")
    calls = stub_pretraining(monkeypatch, cfg)
    cached = cache_path(cfg)
    cached.parent.mkdir(parents=True)
    damage(cached, cfg)
    with pytest.warns(UserWarning, match=rf"pre-training cache {cached} {reason}"):
        assert run_pretraining(cfg) == cached
    assert len(calls) == 1
    assert load_checkpoint(cached)["key"] == cfg.key()
    # now valid: reused without pre-training again
    assert run_pretraining(cfg) == cached and len(calls) == 1


@pytest.mark.parametrize("case", list(BAD_CACHE))
def test_a_broken_given_checkpoint_is_an_error(case, tmp_path, monkeypatch):
    damage, reason = BAD_CACHE[case]
    given = tmp_path / "given.pt"
    cfg = config(tmp_path, "pretrain=sl", f"pretrain.checkpoint={given}")
    calls = stub_pretraining(monkeypatch, cfg)
    damage(given, cfg)
    if case == "foreign key":  # the user's file may come from any pre-training
        assert run_pretraining(cfg) == given
    else:
        with pytest.raises(CheckpointError, match=rf"pretrain.checkpoint={given} {reason}"):
            run_pretraining(cfg)
    assert not calls and not cache_path(cfg).exists()


def test_checkpoint_option_and_config_errors(tmp_path):
    given = tmp_path / "given.pt"
    cfg = config(tmp_path, "pretrain=sl", f"pretrain.checkpoint={given}")
    save_checkpoint(fake_cache(cfg), given)
    assert run_pretraining(cfg) == given
    with pytest.raises(CheckpointError, match="missing.pt"):
        run_pretraining(
            config(tmp_path, "pretrain=sl", f"pretrain.checkpoint={tmp_path}/missing.pt")
        )
    with pytest.raises(ValueError, match="pretrain=none"):
        pretrain(config(tmp_path, "pretrain=none"))
    with pytest.raises(ValueError, match=r"holdout_episodes \[3\] are not among"):
        build_data(config(tmp_path, "pretrain=sl", "pretrain.holdout_episodes=[3]"))
    with pytest.raises(ValueError, match="leaves no episode"):
        build_data(config(tmp_path, "pretrain=sl", f"pretrain.holdout_episodes=[{EPISODE}]"))
