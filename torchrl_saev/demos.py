"""``python -m torchrl_saev.demos stats``: the paper's Table 1 for the demonstrations on disk.

Examples::

    python -m torchrl_saev.demos stats                       # paper ids, every game on disk
    python -m torchrl_saev.demos stats --game Pong --episodes 2-8 --json
    python -m torchrl_saev.demos stats --root ~/demos --game MsPacman --download
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from torchrl_saev.data import (
    DEFAULT_URL,
    PAPER_EPISODES,
    AtariHumanDemos,
    DemoDataError,
    DownloadError,
    default_root,
)
from torchrl_saev.data.layout import DEMO_DB, game_folder, read_demo_db
from torchrl_saev.envs.games import known_games, resolve_game

ALL = "all"


def parse_episodes(text: str) -> list[int] | str:
    """``"1-6,8"`` -> ``[1, 2, 3, 4, 5, 6, 8]``; ``"all"`` -> :data:`ALL` (every id in demo.db)."""
    if text.strip().lower() == ALL:
        return ALL
    ids = []
    for part in text.replace(",", " ").split():
        low, _, high = part.partition("-")
        try:
            ids.extend(range(int(low), int(high or low) + 1))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"bad episode range {part!r}: expected ids like 1-6,8 or 'all'"
            ) from None
    return ids


def default_episodes(root: Path, game: str) -> list[int] | None:
    """The paper's ids when ``root`` holds all of them (the public data), else every id
    (``None``), so that a user's own recordings are listed whole."""
    paper = PAPER_EPISODES.get(game)
    db = game_folder(root, game) / DEMO_DB
    if paper is None or not db.is_file():
        return list(paper) if paper is not None else None
    ids = {record.id for record in read_demo_db(db, game)}
    return list(paper) if set(paper) <= ids else None


def games_on_disk(root: Path) -> list[str]:
    """Games with a ``demo.db`` under ``root``, alphabetically."""
    games = set(known_games())
    names = (db.parent.name.removesuffix("NoFrameskip_v4") for db in root.glob(f"*/{DEMO_DB}"))
    return sorted(name for name in names if name in games)


def game_stats(demos: AtariHumanDemos) -> dict:
    """One row of Table 1 (plus the ids loaded and skipped)."""
    scores = [e.score for e in demos.episodes]
    dates = demos.skipped_datetimes
    return {
        "game": demos.game,
        "worst_score": min(scores),
        "best_score": max(scores),
        "states": len(demos),
        "episodes": len(demos.episodes),
        "episode_ids": list(demos.episode_ids),
        "skipped": [
            {"id": i, "datetime": dates[i], "reason": reason} for i, reason in demos.skipped
        ],
    }


def format_table(rows: list[dict]) -> str:
    """Rows of :func:`game_stats` as a text table, with thousands separators."""
    header = ("Game", "Worst score", "Best score", "# of states", "# of episodes")
    lines = [
        (
            r["game"],
            f"{r['worst_score']:,.0f}",
            f"{r['best_score']:,.0f}",
            f"{r['states']:,}",
            f"{r['episodes']:,}",
        )
        for r in rows
    ]
    widths = [max(len(x) for x in column) for column in zip(header, *lines, strict=True)]
    out = [
        "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w)
            for i, (c, w) in enumerate(zip(line, widths, strict=True))
        )
        for line in [header, *lines]
    ]
    for r in rows:
        for s in r["skipped"]:
            out.append(f"{r['game']}: skipped id {s['id']} ({s['datetime']}): {s['reason']}")
    return "\n".join(out)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m torchrl_saev.demos", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    stats = commands.add_parser("stats", help="Table 1: scores, states and episodes per game")
    stats.add_argument("--root", type=Path, default=None, help="demonstrations root")
    stats.add_argument("--game", nargs="+", default=None, help="games (default: all on disk)")
    stats.add_argument(
        "--episodes",
        type=parse_episodes,
        default=None,
        help="demo ids like 1-6,8 or 'all' (default: the paper's ids, else all)",
    )
    stats.add_argument("--json", action="store_true", help="print JSON instead of a table")
    stats.add_argument("--download", action="store_true", help="fetch missing files first")
    stats.add_argument("--base-url", default=DEFAULT_URL, help="where --download fetches from")
    stats.add_argument("--cache-dir", type=Path, default=None, help="memory-map cache folder")
    return parser


def stats(args: argparse.Namespace) -> list[dict]:
    """Table 1 rows for the games and episodes ``args`` select."""
    root = args.root if args.root is not None else default_root()
    games = [resolve_game(g) for g in args.game] if args.game else games_on_disk(root)
    if not games:
        raise DemoDataError(f"{root}: no <Game>NoFrameskip_v4/{DEMO_DB} found; try --download")
    rows = []
    for game in games:
        if args.episodes is None:
            episodes = default_episodes(root, game)
        else:
            episodes = None if args.episodes == ALL else args.episodes
        # the table lists skipped episodes itself; the loader's warnings would repeat them
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            demos = AtariHumanDemos(
                game,
                root=root,
                episodes=episodes,
                download=args.download,
                base_url=args.base_url,
                cache_dir=args.cache_dir,
            )
        rows.append(game_stats(demos))
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        rows = stats(args)
    except (DemoDataError, DownloadError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    print(json.dumps({"games": rows}, indent=2) if args.json else format_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
