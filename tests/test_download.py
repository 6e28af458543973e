"""download_demos against a local HTTP server serving the read-only public copy.

Checks against the pinned manifest, resuming and broken servers: test_demo_manifest.py."""

from __future__ import annotations

import functools
import http.server
import socket
import threading

import pytest

from torchrl_saev.data import DEFAULT_URL, AtariHumanDemos, DownloadError, download_demos
from torchrl_saev.data.download import fetch

MSPACMAN_5 = "MsPacmanNoFrameskip_v4/data/brownyoda/20181103_155012"


class _LoggingHandler(http.server.SimpleHTTPRequestHandler):
    requests: list[str]

    def log_message(self, format, *args) -> None:  # keep test output clean
        pass

    def do_GET(self) -> None:
        self.requests.append(self.path)
        super().do_GET()


def _serve(handler):
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    return server, thread


@pytest.fixture
def server(demo_root):
    """Serves ``demo_root`` (read-only: GET only) and records the paths requested."""
    handler = type("Handler", (_LoggingHandler,), {"requests": []})
    server, thread = _serve(functools.partial(handler, directory=str(demo_root)))
    yield f"http://127.0.0.1:{server.server_address[1]}", handler.requests
    server.shutdown()
    server.server_close()
    thread.join()


def test_download_fetches_demo_db_and_listed_files(server, demo_root, tmp_path):
    url, requests = server
    fetched = download_demos("MsPacman", tmp_path, episodes=[5], base_url=url, progress=False)
    relative = [
        "MsPacmanNoFrameskip_v4/demo.db",
        f"{MSPACMAN_5}/MsPacmanNoFrameskip-v4.pkl",
        f"{MSPACMAN_5}/MsPacmanNoFrameskip-v4-images.h5.gz",
    ]
    assert fetched == [tmp_path / r for r in relative]
    for r in relative:
        assert (tmp_path / r).read_bytes() == (demo_root / r).read_bytes(), r
    assert requests == [f"/{r}" for r in relative]
    for pattern in ("*.tmp", "*.part", ".download.lock"):
        assert not list(tmp_path.rglob(pattern)), "temp files must be renamed or removed"
    demos = AtariHumanDemos("MsPacman", root=tmp_path, episodes=[5], cache_dir=tmp_path / "c")
    assert len(demos) == 1057 and demos.episodes[0].score == 4020.0


def test_complete_files_are_skipped(server, tmp_path):
    url, requests = server
    download_demos("MsPacman", tmp_path, episodes=[5], base_url=url, progress=False)
    count = len(requests)
    assert download_demos("MsPacman", tmp_path, episodes=[5], base_url=url, progress=False) == []
    assert len(requests) == count, "files already present must not be requested again"
    # a new episode only fetches its own two files
    fetched = download_demos("MsPacman", tmp_path, episodes=[4, 5], base_url=url, progress=False)
    assert [p.name for p in fetched] == [
        "MsPacmanNoFrameskip-v4.pkl",
        "MsPacmanNoFrameskip-v4-images.h5.gz",
    ]
    assert len(requests) == count + 2


def test_dataset_download_reports_a_file_missing_upstream(server, tmp_path):
    url, requests = server
    with pytest.warns(UserWarning) as record:
        demos = AtariHumanDemos(
            "Pong",
            root=tmp_path,
            download=True,
            episodes=[1, 7],
            base_url=url,
            cache_dir=tmp_path / "c",
            progress=False,
        )
    messages = [str(r.message) for r in record]
    assert any("PongNoFrameskip-v4.pkl is not on the server (HTTP 404)" in m for m in messages)
    assert any("Pong demo id 1 (20181103_132257) is incomplete" in m for m in messages)
    assert demos.episode_ids == (7,) and len(demos) == 1880
    # the images file of id 1 exists upstream and was fetched
    assert (tmp_path / "PongNoFrameskip_v4/data/brownyoda/20181103_132257").is_dir()


def test_offline_raises_naming_the_url(tmp_path):
    with socket.socket() as s:  # a port nobody listens on once closed
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"http://127.0.0.1:{port}/base"
    with pytest.raises(DownloadError, match=rf"{url}/MsPacmanNoFrameskip_v4/demo\.db"):
        download_demos("MsPacman", tmp_path, base_url=url, progress=False)
    assert not any(tmp_path.rglob("*"))


def test_the_default_url_is_the_pinned_commit():
    commit = "a72c01e6bbf42d30eababe55330ba701aff32e56"
    assert (
        DEFAULT_URL == f"https://raw.githubusercontent.com/gabrieledcjr/atari_human_demo/{commit}"
    )


def test_short_transfer_keeps_only_the_part_to_resume(tmp_path):
    class Short(http.server.BaseHTTPRequestHandler):
        def log_message(self, format, *args) -> None:
            pass

        def do_GET(self) -> None:
            self.send_response(200)
            self.send_header("Content-Length", "100")
            self.end_headers()
            self.wfile.write(b"0123456789")

    server, thread = _serve(Short)
    url = f"http://127.0.0.1:{server.server_address[1]}/file"
    try:
        with pytest.raises(DownloadError, match=r"/file got 10 bytes, Content-Length said 100"):
            fetch(url, tmp_path / "file", progress=False)
    finally:
        server.shutdown()
        server.server_close()
        thread.join()
    # never the file itself: only its .part, which the next download resumes
    assert [p.name for p in tmp_path.iterdir()] == ["file.part"]
    assert (tmp_path / "file.part").read_bytes() == b"0123456789"


def test_server_error_raises(tmp_path):
    class Broken(http.server.BaseHTTPRequestHandler):
        def log_message(self, format, *args) -> None:
            pass

        def do_GET(self) -> None:
            self.send_error(503)

    server, thread = _serve(Broken)
    url = f"http://127.0.0.1:{server.server_address[1]}"
    try:
        with pytest.raises(DownloadError, match=r"demo\.db: HTTP 503"):
            download_demos("Pong", tmp_path, base_url=url, progress=False)
    finally:
        server.shutdown()
        server.server_close()
        thread.join()
