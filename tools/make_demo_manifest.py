"""Writes ``torchrl_saev/data/demo_manifest.json`` from a clone of the demonstrations repository.

The manifest pins the files the library downloads (:func:`torchrl_saev.data.download_demos`)
to one commit of github.com/gabrieledcjr/atari_human_demo: every game's ``demo.db`` and the
data files of every row it lists, each with its size and git blob SHA-1, as ``git ls-tree
-r -l`` reports them. A blob the clone lacks (``ls-tree`` prints its size as ``BAD``) keeps
its SHA-1, the tree's word for it, and gets size ``null``. Usage::

    python tools/make_demo_manifest.py /path/to/atari_human_demo[.git] [--commit a72c01e]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from torchrl_saev.data.layout import DEMO_DB, game_dirname, read_demo_db

REPOSITORY = "gabrieledcjr/atari_human_demo"
GAMES = ("MsPacman", "Pong")
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "torchrl_saev" / "data" / "demo_manifest.json"


def git(mirror: Path, *args: str) -> bytes:
    return subprocess.run(["git", "-C", str(mirror), *args], check=True, capture_output=True).stdout


def tree(mirror: Path, commit: str) -> dict[str, tuple[str, int | None]]:
    """``path -> (blob SHA-1, size or None)`` for every file at ``commit``."""
    files = {}
    for line in git(mirror, "ls-tree", "-r", "-l", "-z", commit).split(b"\0"):
        if not line:
            continue
        meta, _, path = line.decode().partition("\t")
        _mode, kind, sha, size = meta.split()
        if kind == "blob":
            files[path] = (sha, None if size == "BAD" else int(size))
    return files


def game_files(mirror: Path, files: dict, game: str) -> list[str]:
    """``demo.db`` and the data files of its rows, relative to the repository root."""
    dirname = game_dirname(game)
    db_path = f"{dirname}/{DEMO_DB}"
    if db_path not in files:
        raise SystemExit(f"{db_path} is not in the tree")
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / DEMO_DB
        db.write_bytes(git(mirror, "cat-file", "blob", files[db_path][0]))
        records = read_demo_db(db, game)
    paths = [db_path]
    for record in records:
        paths += [f"{dirname}/{relative}" for relative in record.relative_files()]
    missing = [p for p in paths if p not in files]
    if missing:
        raise SystemExit(f"demo.db of {game} lists files the tree lacks: {missing}")
    return paths


def manifest(mirror: Path, commit: str, games=GAMES) -> dict:
    full = git(mirror, "rev-parse", "--verify", f"{commit}^{{commit}}").decode().strip()
    files = tree(mirror, full)
    paths = sorted(p for game in games for p in game_files(mirror, files, game))
    return {
        "repository": f"https://github.com/{REPOSITORY}",
        "commit": full,
        "base_url": f"https://raw.githubusercontent.com/{REPOSITORY}/{full}",
        "digest": "git blob SHA-1: sha1(b'blob <size>\\0' + content)",
        "files": [{"path": p, "size": files[p][1], "sha1": files[p][0]} for p in paths],
    }


def render(data: dict) -> str:
    """JSON with one line per file, so that a new pin reads as a short diff."""
    head = json.dumps({k: v for k, v in data.items() if k != "files"}, indent=1)
    body = ",\n".join(f"  {json.dumps(f)}" for f in data["files"])
    return f'{head[:-2]},\n "files": [\n{body}\n ]\n}}\n'


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mirror", type=Path, help="a clone (or bare git dir) of the repository")
    parser.add_argument("--commit", default="a72c01e", help="the commit to pin")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    data = manifest(args.mirror, args.commit)
    args.out.write_text(render(data))
    known = [f["size"] for f in data["files"] if f["size"] is not None]
    print(f"{args.out}: {len(data['files'])} files, {sum(known):,} bytes of known size")
    return 0


if __name__ == "__main__":
    sys.exit(main())
