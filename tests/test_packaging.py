"""The package as a user installs it: a wheel (and sdist) that carries the configs and
whose commands run from a fresh venv, outside any checkout."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest
from setuptools import find_packages

ROOT = Path(__file__).resolve().parents[1]


def test_pyproject_lists_every_package_and_maps_conf():
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = find_packages(str(ROOT), include=["torchrl_saev", "torchrl_saev.*"])
    assert sorted(tool["packages"]) == sorted([*found, "torchrl_saev.conf"])
    assert tool["package-dir"] == {"torchrl_saev.conf": "conf"}


def test_the_version_comes_from_the_package_metadata():
    from importlib.metadata import version

    import torchrl_saev

    assert torchrl_saev.__version__ == version("torchrl_saev")


def conf_files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*.yaml")}


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    # no isolation: the build backend (setuptools) is already in the test venv, and an
    # isolated build would download it again
    cmd = [sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(ROOT)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out


def test_the_wheel_and_sdist_carry_every_config(dist):
    (wheel,) = dist.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    packaged = {n.removeprefix("torchrl_saev/conf/") for n in names}
    assert conf_files(ROOT / "conf") <= packaged
    assert "torchrl_saev/data/demo_manifest.json" in names
    assert not any(n.startswith("conf/") for n in names)  # only inside the package
    # the published pre-trained networks stay in the repository (docs/results/pretrained)
    assert not any(n.endswith(".pt") or "pretrained/" in n for n in names)
    (sdist,) = dist.glob("*.tar.gz")
    import tarfile

    with tarfile.open(sdist) as tar:
        members = {m.name.split("/", 1)[1] for m in tar.getmembers() if "/" in m.name}
    assert {f"conf/{name}" for name in conf_files(ROOT / "conf")} <= members
    assert not any(n.endswith(".pt") or "pretrained/" in n for n in members)


@pytest.fixture(scope="module")
def wheel_venv(dist, tmp_path_factory) -> Path:
    """A fresh venv with the wheel installed (``--no-deps``): its dependencies come from
    the test venv's site-packages through a ``.pth`` line, which Python does not scan for
    further ``.pth`` files, so the test venv's editable hook (the checkout) stays off."""
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    Path(site, "test_venv_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    (wheel,) = dist.glob("*.whl")
    install = [str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)]
    subprocess.run(install, check=True, timeout=300)
    return venv


def run_installed(venv: Path, cwd: Path, *args: str, timeout: float = 600) -> str:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    # the user's caches, kept out of the home directory
    env["TORCHRL_SAEV_CACHE"] = str(cwd / "cache")
    env["TORCHRL_SAEV_DEMO_CACHE"] = str(cwd / "memmap")
    proc = subprocess.run(
        [str(venv / "bin" / "python"), *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


@pytest.mark.slow
def test_the_installed_commands_run_outside_the_checkout(wheel_venv, tmp_path, demo_root):
    where = run_installed(
        wheel_venv,
        tmp_path,
        "-c",
        "import json, sys, torchrl_saev; print(torchrl_saev.__file__); print(json.dumps(sys.path))",
    )
    module_file, path = where.splitlines()
    assert module_file.startswith(str(wheel_venv)), module_file
    # the checkout's own folder (where its torchrl_saev/ is) is not importable; the test
    # venv's site-packages may lie inside it
    assert str(ROOT) not in json.loads(path) and "" not in json.loads(path)[1:]
    # the packaged configs, and a user's own config directory adding to them
    shown = run_installed(
        wheel_venv, tmp_path, "-m", "torchrl_saev.train", "+exp=smoke", "--cfg", "job"
    )
    assert "total_steps: 3000" in shown and "a3ctb" in shown
    mine = tmp_path / "my_conf" / "exp"
    mine.mkdir(parents=True)
    (mine / "mine.yaml").write_text("# @package _global_\ngame: Breakout\n")
    shown = run_installed(
        wheel_venv,
        tmp_path,
        "-m",
        "torchrl_saev.train",
        f"--config-dir={tmp_path / 'my_conf'}",
        "+exp=mine",
        "--cfg",
        "job",
    )
    assert "game: Breakout" in shown
    # the smoke run, a pre-training smoke, the report, the demonstrations' table
    run = tmp_path / "run"
    run_installed(
        wheel_venv,
        tmp_path,
        "-m",
        "torchrl_saev.train",
        "+exp=smoke",
        f"run_dir={run}",
        "total_steps=800",
        "eval.interval=400",
        "eval.steps=100",
    )
    assert [line.split(",")[0] for line in (run / "scores.csv").read_text().splitlines()] == [
        "step",
        "400",
        "800",
    ]
    printed = run_installed(
        wheel_venv,
        tmp_path,
        "-m",
        "torchrl_saev.pretrain",
        "game=Pong",
        "pretrain=sl",
        "pretrain.updates=20",
        "pretrain.log_interval=10",
        f"demos.root={demo_root}",
        "demos.download=false",
        "demos.episodes=[2]",
        f"run_dir={tmp_path / 'pre'}",
        f"pretrain.cache_dir={tmp_path / 'cache'}",
    )
    assert printed.strip().endswith(".pt") and Path(printed.strip().splitlines()[-1]).is_file()
    run_installed(wheel_venv, tmp_path, "-m", "torchrl_saev.report", str(run), "--out", "rep")
    assert (tmp_path / "rep" / "curves.png").is_file()
    table = run_installed(
        wheel_venv,
        tmp_path,
        "-m",
        "torchrl_saev.demos",
        "stats",
        "--root",
        str(demo_root),
        "--game",
        "Pong",
        "--episodes",
        "2",
    )
    assert any(line.startswith("Pong ") for line in table.splitlines()), table
    shown = run_installed(wheel_venv, tmp_path, "-m", "torchrl_saev.record", "--cfg", "job")
    assert "game:" in shown
