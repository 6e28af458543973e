"""The pinned manifest, downloads checked against it (broken, resumed, refused) and
``python -m torchrl_saev.demos verify``.

The server is a local one serving a small copy of the public Pong folder (demo.db and
episode 7's two files); the shipped manifest is what the downloads are checked against.
"""

from __future__ import annotations

import hashlib
import http.server
import importlib.util
import json
import os
import shutil
import socket
import threading
import tomllib
import urllib.parse
from pathlib import Path

import pytest

import torchrl_saev.data.download as download_mod
import torchrl_saev.data.manifest as manifest_mod
from torchrl_saev.data import AtariHumanDemos, DemoDataError, DownloadError, download_demos
from torchrl_saev.data.layout import read_demo_db
from torchrl_saev.data.manifest import pinned_manifest, verify_demos
from torchrl_saev.demos import main as demos_main

COMMIT = "a72c01e6bbf42d30eababe55330ba701aff32e56"
PONG = "PongNoFrameskip_v4"
EPISODE_7 = "data/irll-sd01/20181209_185758"
PKL = f"{EPISODE_7}/PongNoFrameskip-v4.pkl"
IMAGES = f"{EPISODE_7}/PongNoFrameskip-v4-images.h5.gz"
SERVED = ("demo.db", PKL, IMAGES)
PONG_1_PKL = f"{PONG}/data/brownyoda/20181103_132257/PongNoFrameskip-v4.pkl"
MIRROR = Path(
    os.environ.get("TORCHRL_SAEV_DEMO_MIRROR", "/work/.mirror/gabrieledcjr+atari_human_demo/repo")
)


def git_blob_sha1(data: bytes) -> str:
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def flip_byte(path: Path, offset: int) -> None:
    data = bytearray(path.read_bytes())
    data[offset] ^= 0xFF
    path.write_bytes(bytes(data))


def copy_files(demo_root: Path, root: Path, game_dir: str, relative) -> Path:
    """Writable copies (copyfile: the source is read-only) of ``relative`` under ``root``."""
    for rel in relative:
        dest = root / game_dir / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(demo_root / game_dir / rel, dest)
    return root


@pytest.fixture(autouse=True)
def fresh_process_memo(monkeypatch):
    """Each test starts as a new process would: no digests remembered in memory."""
    monkeypatch.setattr(manifest_mod, "_IN_PROCESS", {})


@pytest.fixture
def hashes(monkeypatch) -> list[Path]:
    """The files hashed from here on."""
    calls = []
    real = manifest_mod.blob_sha1

    def counting(path):
        calls.append(Path(path))
        return real(path)

    monkeypatch.setattr(manifest_mod, "blob_sha1", counting)
    monkeypatch.setattr(download_mod, "blob_sha1", counting)
    return calls


# --- a server that can break -----------------------------------------------------------------


class RangeHandler(http.server.BaseHTTPRequestHandler):
    """Serves ``directory``; honours ``Range: bytes=N-`` unless ``honour_range`` is off; the
    first GET of a path in ``die_after`` stops after that many bytes and drops the
    connection. ``log`` records ``(path, Range header)`` of every request."""

    directory: Path
    log: list
    die_after: dict
    honour_range = True

    def log_message(self, format, *args) -> None:  # keep test output clean
        pass

    def do_GET(self) -> None:
        asked = self.headers.get("Range")
        self.log.append((self.path, asked))
        file = self.directory / urllib.parse.unquote(self.path.lstrip("/"))
        if not file.is_file():
            self.send_error(404)
            return
        data = file.read_bytes()
        start = 0
        if asked and self.honour_range:
            start = int(asked.removeprefix("bytes=").split("-")[0])
            self.send_response(206)
            self.send_header("Content-Range", f"bytes {start}-{len(data) - 1}/{len(data)}")
        else:
            self.send_response(200)
        body = data[start:]
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        cut = self.die_after.pop(self.path, None)
        if cut is None:
            self.wfile.write(body)
            return
        self.wfile.write(body[:cut])
        self.wfile.flush()
        self.close_connection = True
        self.connection.shutdown(socket.SHUT_RDWR)


@pytest.fixture
def served(demo_root, tmp_path):
    """``(base URL, handler class, served folder)`` for a copy of Pong's demo.db and episode 7."""
    folder = copy_files(demo_root, tmp_path / "served", PONG, SERVED)
    handler = type("Handler", (RangeHandler,), {"directory": folder, "log": [], "die_after": {}})
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}", handler, folder / PONG
    server.shutdown()
    server.server_close()
    thread.join()


def download(url: str, root: Path) -> list[Path]:
    return download_demos("Pong", root, episodes=[7], base_url=url, progress=False)


def leftovers(root: Path) -> list[Path]:
    return [p for pattern in ("*.part", "*.tmp", ".download.lock") for p in root.rglob(pattern)]


def test_a_good_download_is_checked_and_remembered(served, demo_root, tmp_path, hashes):
    url, handler, _ = served
    root = tmp_path / "root"
    assert download(url, root) == [root / PONG / rel for rel in SERVED]
    for rel in SERVED:
        assert (root / PONG / rel).read_bytes() == (demo_root / PONG / rel).read_bytes()
    assert leftovers(root) == []
    assert len(hashes) == 3
    memo = json.loads((root / PONG / ".verified.json").read_text())["files"]
    pinned = pinned_manifest().game_files("Pong")
    assert {rel: entry[2] for rel, entry in memo.items()} == {r: pinned[r].sha1 for r in SERVED}
    # a later process neither requests nor hashes them again
    manifest_mod._IN_PROCESS.clear()
    requests = len(handler.log)
    assert download(url, root) == []
    assert len(handler.log) == requests and len(hashes) == 3
    assert verify_demos("Pong", root) == [
        f"{root / PONG / rel}: missing" for rel in sorted(pinned) if rel not in SERVED
    ]
    assert len(hashes) == 3


def test_a_corrupted_byte_is_refused(served, tmp_path):
    url, _, folder = served
    flip_byte(folder / PKL, 1000)
    actual = git_blob_sha1((folder / PKL).read_bytes())
    expected = pinned_manifest().game_files("Pong")[PKL].sha1
    with pytest.raises(DownloadError) as err:
        download(url, tmp_path / "root")
    message = str(err.value)
    assert f"{tmp_path / 'root' / PONG / PKL}: git blob SHA-1 {actual}" in message
    assert f"expected {expected}" in message and f"{url}/{PONG}/{PKL}" in message
    assert not (tmp_path / "root" / PONG / PKL).exists()
    assert leftovers(tmp_path / "root") == []


def test_a_truncated_file_is_refused(served, tmp_path):
    url, _, folder = served
    size = (folder / IMAGES).stat().st_size
    os.truncate(folder / IMAGES, size // 2)
    with pytest.raises(
        DownloadError, match=rf"\({size // 2:,} bytes\), expected \w+ \({size:,} bytes"
    ):
        download(url, tmp_path / "root")
    assert not (tmp_path / "root" / PONG / IMAGES).exists()
    assert leftovers(tmp_path / "root") == []


def test_a_broken_transfer_resumes_with_a_range_request(served, demo_root, tmp_path):
    url, handler, _ = served
    path = f"/{PONG}/{PKL}"
    handler.die_after[path] = 100_000
    with pytest.raises(DownloadError, match=r"\.pkl got 100000 bytes, Content-Length said"):
        download(url, tmp_path / "root")
    part = tmp_path / "root" / PONG / f"{PKL}.part"
    assert part.stat().st_size == 100_000 and not part.with_suffix("").exists()
    download(url, tmp_path / "root")
    assert handler.log.count((path, "bytes=100000-")) == 1
    assert (tmp_path / "root" / PONG / PKL).read_bytes() == (demo_root / PONG / PKL).read_bytes()
    assert leftovers(tmp_path / "root") == []


def test_a_server_ignoring_range_restarts_the_file(served, demo_root, tmp_path):
    url, handler, _ = served
    handler.honour_range = False
    handler.die_after[f"/{PONG}/{PKL}"] = 100_000
    with pytest.raises(DownloadError, match=r"kept in .*\.pkl\.part"):
        download(url, tmp_path / "root")
    download(url, tmp_path / "root")  # the whole file again, written from its start
    assert (tmp_path / "root" / PONG / PKL).read_bytes() == (demo_root / PONG / PKL).read_bytes()


def test_a_complete_part_is_checked_without_a_request(served, demo_root, tmp_path):
    url, handler, _ = served
    root = copy_files(demo_root, tmp_path / "root", PONG, ["demo.db"])
    part = root / PONG / f"{PKL}.part"
    part.parent.mkdir(parents=True)
    shutil.copyfile(demo_root / PONG / PKL, part)
    download(url, root)
    assert [p for p, _ in handler.log] == [f"/{PONG}/{IMAGES}"]
    assert (root / PONG / PKL).is_file() and not part.exists()


def test_a_missing_data_file_warns_and_a_missing_game_raises(served, tmp_path):
    url, _, folder = served
    (folder / IMAGES).unlink()
    with pytest.warns(UserWarning, match=r"images\.h5\.gz is not on the server \(HTTP 404\)"):
        fetched = download(url, tmp_path / "root")
    assert [p.name for p in fetched] == ["demo.db", "PongNoFrameskip-v4.pkl"]
    with pytest.raises(DownloadError, match=r"MsPacmanNoFrameskip_v4/demo\.db: HTTP 404"):
        download_demos("MsPacman", tmp_path / "root", base_url=url, progress=False)
    assert not (tmp_path / "root" / "MsPacmanNoFrameskip_v4").exists()


def test_a_bad_file_on_disk_is_reported(served, tmp_path):
    url, _, _ = served
    root = tmp_path / "root"
    download(url, root)
    flip_byte(root / PONG / IMAGES, 10)
    os.utime(root / PONG / IMAGES, ns=(0, 10**18))  # never the remembered mtime
    actual = git_blob_sha1((root / PONG / IMAGES).read_bytes())
    expected = pinned_manifest().game_files("Pong")[IMAGES].sha1
    with pytest.raises(DownloadError) as err:
        download(url, root)
    assert str(err.value).startswith(
        f"{root / PONG / IMAGES}: wrong digest: git blob SHA-1 {actual}, expected {expected}"
    )
    assert (root / PONG / IMAGES).is_file(), "a user's file is reported, not deleted"


# --- the shipped manifest --------------------------------------------------------------------


def test_the_manifest_pins_every_file_of_both_games(demo_root):
    manifest = pinned_manifest()
    assert manifest.commit == COMMIT
    assert (
        manifest.base_url
        == f"https://raw.githubusercontent.com/gabrieledcjr/atari_human_demo/{COMMIT}"
    )
    assert manifest.games() == ["MsPacman", "Pong"]
    for game in ("MsPacman", "Pong"):
        records = read_demo_db(demo_root / f"{game}NoFrameskip_v4" / "demo.db", game)
        assert [r.id for r in records] == list(range(1, 9))
        expected = {"demo.db", *(f for r in records for f in r.relative_files())}
        assert set(manifest.game_files(game)) == expected
    by_path = {f.path: f for f in manifest.files}
    assert len(by_path) == len(manifest.files) == 34
    assert by_path[PONG_1_PKL].size is None
    assert by_path[PONG_1_PKL].sha1 == "32ecf0dd478caa22f7a3fad6a417013a8337ead8"


def test_the_manifest_matches_every_file_of_the_public_copy(demo_root):
    by_path = {f.path: f for f in pinned_manifest().files}
    on_disk = sorted(
        p.relative_to(demo_root).as_posix()
        for game in ("MsPacman", "Pong")
        for p in (demo_root / f"{game}NoFrameskip_v4").rglob("*")
        if p.is_file() and (p.name == "demo.db" or "/data/" in p.as_posix())
    )
    assert set(on_disk) == set(by_path) - {PONG_1_PKL}  # the copy lacks only that one
    for path in on_disk:
        data = (demo_root / path).read_bytes()
        assert (len(data), git_blob_sha1(data)) == (by_path[path].size, by_path[path].sha1), path


@pytest.mark.skipif(not MIRROR.is_dir(), reason="no clone of gabrieledcjr/atari_human_demo")
def test_the_tool_writes_the_shipped_manifest():
    tool = Path(__file__).resolve().parents[1] / "tools" / "make_demo_manifest.py"
    spec = importlib.util.spec_from_file_location("make_demo_manifest", tool)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert (
        module.render(module.manifest(MIRROR, "a72c01e")) == manifest_mod.MANIFEST_PATH.read_text()
    )


def test_the_manifest_is_package_data():
    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    data = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]["package-data"]
    assert "demo_manifest.json" in data["torchrl_saev.data"]
    assert manifest_mod.MANIFEST_PATH.parent == Path(manifest_mod.__file__).parent


# --- verifying a root ------------------------------------------------------------------------


def test_the_memo_avoids_hashing_again_until_a_file_changes(demo_root, tmp_path, hashes):
    root = copy_files(demo_root, tmp_path / "root", PONG, SERVED)
    missing = [
        f"{root / PONG / rel}: missing"
        for rel in sorted(pinned_manifest().game_files("Pong"))
        if rel not in SERVED
    ]
    assert verify_demos("Pong", root) == missing and len(hashes) == 3
    assert verify_demos("Pong", root) == missing and len(hashes) == 3
    flip_byte(root / PONG / PKL, 5)
    os.utime(root / PONG / PKL, ns=(0, 10**18))
    problems = verify_demos("Pong", root)
    assert hashes[3:] == [root / PONG / PKL]
    assert [p for p in problems if "missing" not in p] == [
        f"{root / PONG / PKL}: wrong digest: git blob SHA-1 "
        f"{git_blob_sha1((root / PONG / PKL).read_bytes())}, "
        f"expected {pinned_manifest().game_files('Pong')[PKL].sha1}"
    ]
    assert not (root / PONG / ".verified.json").exists(), "a root read is never written to"


def test_the_loader_verifies_the_public_copy_without_writing_to_it(demo_root, demo_cache):
    with pytest.warns(UserWarning, match=r"Pong demo id 1 \(20181103_132257\) is incomplete"):
        demos = AtariHumanDemos("Pong", root=demo_root, episodes=[1, 7], cache_dir=demo_cache)
    assert demos.episode_ids == (7,) and len(demos) == 1880
    assert not list(demo_root.rglob(".verified.json"))


def test_the_loader_refuses_a_changed_file(demo_root, tmp_path):
    root = copy_files(demo_root, tmp_path / "root", PONG, SERVED)
    flip_byte(root / PONG / IMAGES, 100)
    actual = git_blob_sha1((root / PONG / IMAGES).read_bytes())
    with pytest.raises(DemoDataError, match=rf"{IMAGES}: wrong digest: git blob SHA-1 {actual}"):
        AtariHumanDemos("Pong", root=root, episodes=[7], cache_dir=tmp_path / "c")
    flip_byte(root / PONG / "demo.db", 4000)  # checked before it is read
    with pytest.raises(DemoDataError, match=r"demo\.db: wrong digest.*verify=False"):
        AtariHumanDemos("Pong", root=root, episodes=[7], cache_dir=tmp_path / "c")


# --- python -m torchrl_saev.demos download / verify -----------------------------------------


def test_demos_verify_names_the_one_bad_file(demo_root, tmp_path, capsys):
    game_dir = "MsPacmanNoFrameskip_v4"
    root = copy_files(
        demo_root, tmp_path / "root", game_dir, pinned_manifest().game_files("MsPacman")
    )
    bad = next((root / game_dir / "data").rglob("*.pkl"))
    flip_byte(bad, 12345)
    assert demos_main(["verify", "--game", "MsPacman", "--root", str(root)]) == 1
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"{bad}: wrong digest: git blob SHA-1 ")
    assert demos_main(["verify", "--game", "MsPacman", "--root", str(demo_root)]) == 0
    out = capsys.readouterr()
    assert out.err == "" and out.out.strip().endswith(
        "17 pinned files of MsPacman match the manifest"
    )
    # every pinned game by default: the public copy lacks one file
    assert demos_main(["verify", "--root", str(demo_root)]) == 1
    assert capsys.readouterr().err.splitlines() == [f"{demo_root / PONG_1_PKL}: missing"]


def test_demos_download(served, tmp_path, capsys):
    url, _, _ = served
    argv = ["download", "--game", "Pong", "--root", str(tmp_path), "--base-url", url]
    assert demos_main([*argv, "--episodes", "7"]) == 0
    assert "Pong: 3 file(s) fetched" in capsys.readouterr().out
    assert (tmp_path / PONG / PKL).is_file()
