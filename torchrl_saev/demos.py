"""``python -m torchrl_saev.demos stats``: the paper's Table 1 for the demonstrations on disk;
``download`` and ``verify``: fetch them, check them against the pinned manifest;
``export``: write them as a local Minari dataset (the ``minari`` extra).

Examples::

    python -m torchrl_saev.demos stats                       # paper ids, every game on disk
    python -m torchrl_saev.demos stats --game Pong --episodes 2-8 --json
    python -m torchrl_saev.demos stats --root ~/demos --game MsPacman --download
    python -m torchrl_saev.demos stats --root ~/recordings --no-verify   # your own recordings
    python -m torchrl_saev.demos download --game Pong
    python -m torchrl_saev.demos verify --root ../shared/atari_human_demo   # exit 1 if bad
    python -m torchrl_saev.demos export --format minari --game Pong   # demos.source=minari:<id>
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from torchrl_saev.cli.errors import run_command
from torchrl_saev.data import (
    DEFAULT_URL,
    PAPER_EPISODES,
    AtariHumanDemos,
    DemoDataError,
    default_root,
    download_demos,
)
from torchrl_saev.data.layout import DEMO_DB, game_folder, read_demo_db
from torchrl_saev.data.manifest import pinned_manifest, verify_demos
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


def positive_int(text: str) -> int:
    """An argparse type: a whole number >= 1 (``--games``, ``--states``)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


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
    stats.add_argument("--game", nargs="+", default=None, help="games (default: all on disk)")
    add_loading_options(stats)
    stats.add_argument("--json", action="store_true", help="print JSON instead of a table")
    stats.add_argument("--base-url", default=DEFAULT_URL, help="where --download fetches from")
    _add_download_parser(commands)
    _add_verify_parser(commands)
    _add_export_parser(commands)
    for command in commands.choices.values():
        command.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    return parser


def _add_download_parser(commands) -> None:
    download = commands.add_parser(
        "download", help="fetch a game's demonstrations from the pinned commit, checked"
    )
    download.add_argument("--game", required=True, help="the game, e.g. Pong")
    download.add_argument("--root", type=Path, default=None, help="demonstrations root")
    download.add_argument("--episodes", type=parse_episodes, default=None, help="ids (all)")
    download.add_argument("--base-url", default=DEFAULT_URL, help="where to fetch from")


def _add_verify_parser(commands) -> None:
    verify = commands.add_parser(
        "verify", help="check the files on disk against the pinned manifest (exit 1 if bad)"
    )
    verify.add_argument("--game", nargs="+", default=None, help="games (default: all pinned)")
    verify.add_argument("--root", type=Path, default=None, help="demonstrations root")


def _add_export_parser(commands) -> None:
    export = commands.add_parser(
        "export", help="write a game's demonstrations as a local Minari dataset"
    )
    export.add_argument("--format", required=True, choices=["minari"], help="the format")
    export.add_argument("--game", required=True, help="the game, e.g. Pong")
    add_loading_options(export)
    export.add_argument(
        "--dataset-id", default=None, help="Minari id (default atari_human_demo/<game>/human-v0)"
    )
    export.add_argument(
        "--minari-root",
        type=Path,
        default=None,
        help="Minari datasets root (default $MINARI_DATASETS_PATH or ~/.minari/datasets)",
    )
    export.add_argument("--force", action="store_true", help="replace a dataset of that id")


def add_loading_options(command: argparse.ArgumentParser) -> None:
    """The options of the commands that load demonstrations (``stats``, ``export``,
    ``python -m torchrl_saev.inspect``)."""
    command.add_argument("--root", type=Path, default=None, help="demonstrations root")
    command.add_argument(
        "--episodes",
        type=parse_episodes,
        default=None,
        help="demo ids like 1-6,8 or 'all' (default: the paper's ids, else all)",
    )
    command.add_argument("--download", action="store_true", help="fetch missing files first")
    command.add_argument("--cache-dir", type=Path, default=None, help="memory-map cache folder")
    command.add_argument(
        "--no-verify",
        dest="verify",
        action="store_false",
        help="do not check the files against the pinned manifest (for your own recordings)",
    )


def load_demos(args: argparse.Namespace, game: str, **options) -> AtariHumanDemos:
    """``game``'s demonstrations as :func:`add_loading_options`' options select them (the
    paper's ids by default, else every episode on disk); ``options`` go to the loader."""
    root = args.root if args.root is not None else default_root()
    if args.episodes is None:
        episodes = default_episodes(root, game)
    else:
        episodes = None if args.episodes == ALL else args.episodes
    return AtariHumanDemos(
        game,
        root=root,
        episodes=episodes,
        download=args.download,
        cache_dir=args.cache_dir,
        verify=args.verify,
        **options,
    )


def download(args: argparse.Namespace) -> str:
    """Fetches ``args.game``'s files into ``args.root``; a one-line summary."""
    episodes = None if args.episodes in (None, ALL) else args.episodes
    fetched = download_demos(
        args.game, args.root, episodes=episodes, base_url=args.base_url, progress=True
    )
    root = args.root if args.root is not None else default_root()
    return f"{resolve_game(args.game)}: {len(fetched)} file(s) fetched into {root}, all checked"


def verify(args: argparse.Namespace) -> tuple[list[str], str]:
    """The problem lines (one per bad file) for the games ``args`` select, and a summary."""
    root = args.root if args.root is not None else default_root()
    games = [resolve_game(g) for g in args.game] if args.game else pinned_manifest().games()
    problems = [line for game in games for line in verify_demos(game, root)]
    count = sum(len(pinned_manifest().game_files(g)) for g in games)
    return problems, f"{root}: {count} pinned files of {', '.join(games)} match the manifest"


def export(args: argparse.Namespace) -> str:
    """Writes ``args.game``'s demonstrations as a Minari dataset; a one-line summary."""
    from torchrl_saev.data.minari_demos import default_dataset_id, export_minari, import_minari

    import_minari()  # before decoding anything, which may take minutes
    game = resolve_game(args.game)
    demos = load_demos(args, game)
    dataset_id = args.dataset_id or default_dataset_id(game)
    path = export_minari(
        demos, dataset_id, minari_root=args.minari_root, verified=args.verify, force=args.force
    )
    steps = len(demos) - len(demos.episodes)  # an episode's last row is its final frame
    return (
        f"{game}: {len(demos.episodes)} episode(s), {steps:,} steps written as Minari dataset "
        f"{dataset_id} in {path}; train on it with demos.source=minari:{dataset_id}"
    )


def stats(args: argparse.Namespace) -> list[dict]:
    """Table 1 rows for the games and episodes ``args`` select."""
    root = args.root if args.root is not None else default_root()
    games = [resolve_game(g) for g in args.game] if args.game else games_on_disk(root)
    if not games:
        raise DemoDataError(f"{root}: no <Game>NoFrameskip_v4/{DEMO_DB} found; try --download")
    rows = []
    for game in games:
        # the table lists skipped episodes itself; the loader's warnings would repeat them
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            demos = load_demos(args, game, base_url=args.base_url)
        rows.append(game_stats(demos))
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    commands = {
        "download": _run_download,
        "verify": _run_verify,
        "stats": _run_stats,
        "export": _run_export,
    }
    return run_command("demos", lambda: commands[args.command](args), verbose=args.verbose)


def _run_stats(args: argparse.Namespace) -> int:
    rows = stats(args)
    print(json.dumps({"games": rows}, indent=2) if args.json else format_table(rows))
    return 0


def _run_export(args: argparse.Namespace) -> int:
    print(export(args))
    return 0


def _run_download(args: argparse.Namespace) -> int:
    print(download(args))
    return 0


def _run_verify(args: argparse.Namespace) -> int:
    problems, summary = verify(args)
    for line in problems:
        print(line, file=sys.stderr)
    if problems:
        return 1
    print(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
