"""``python -m torchrl_saev.inspect <checkpoint or run dir> [...] --game G [--states 8]``:
what each network looks at in a few demonstration states, as one PNG grid.

One row per state (fixed: evenly spaced over the decision states of the chosen
demonstration episodes), its newest frame, then for each checkpoint Grad-CAM on conv3 for
the chosen (argmax) action's logit and for the value, and the gradient saliency map
(:mod:`torchrl_saev.reporting.saliency`; the ``inspect`` extra).

A checkpoint is a training checkpoint (``<run>/checkpoints/last.pt``), a pre-training one
(``<run>/pretrain/last.pt``, a cached ``<game>_<name>_<hash>.pt`` or a published network,
by file or short name) or a run directory (its training checkpoint, else its pre-training
one).

Examples::

    python -m torchrl_saev.inspect ~/.cache/torchrl_saev/pretrain/Pong_sl_*.pt --game Pong
    python -m torchrl_saev.inspect MsPacman_sl_v_ae_s0 --game MsPacman
    python -m torchrl_saev.inspect runs/a runs/b --game Pong --episodes 2 --labels A B
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from torchrl_saev.artefacts.checkpoint import CheckpointError
from torchrl_saev.cli.checkpoint_network import CheckpointNetwork, load_checkpoint_network
from torchrl_saev.cli.errors import run_command
from torchrl_saev.data import AtariHumanDemos
from torchrl_saev.demos import add_loading_options, load_demos, positive_int
from torchrl_saev.envs.games import action_meanings, minimal_action_set, resolve_game
from torchrl_saev.reporting.saliency import (
    DEFAULT_TITLE,
    import_captum,
    plot_saliency_grid,
    saliency_maps,
)


def load_network(path: str | Path, game: str, label: str | None = None) -> CheckpointNetwork:
    """The network of the checkpoint or run directory ``path``
    (:func:`~torchrl_saev.cli.checkpoint_network.load_checkpoint_network`), which must be of
    ``game``; ``label`` replaces its column label.

    Raises:
        CheckpointError: naming the file, when it cannot be read, holds no network, is of
            another game (naming both) or its layers do not fit ``game``'s network.
    """
    loaded = load_checkpoint_network(path)
    game = resolve_game(game)
    if loaded.game != game:
        raise CheckpointError(f"checkpoint {loaded.path} is of {loaded.game}, not of {game}")
    actions = len(minimal_action_set(game))
    if loaded.network.fc2.out_features != actions:
        raise CheckpointError(
            f"checkpoint {loaded.path}: its policy head has "
            f"{loaded.network.fc2.out_features} actions, {game} has {actions}"
        )
    return loaded if label is None else dataclasses.replace(loaded, label=label)


def demo_state_rows(demos: AtariHumanDemos, count: int) -> np.ndarray:
    """``count`` rows of ``demos`` evenly spaced over its decision rows (``mask``), the
    first and the last included (all of them when there are fewer)."""
    decisions = np.flatnonzero(demos.data["mask"].numpy())
    count = min(count, len(decisions))
    return decisions[np.linspace(0, len(decisions) - 1, count).round().astype(np.int64)]


def inspect_networks(
    networks: Sequence[CheckpointNetwork], demos: AtariHumanDemos, states: int = 8
) -> Figure:
    """The grid of :func:`~torchrl_saev.reporting.saliency.plot_saliency_grid` for
    ``networks`` on ``states`` states of ``demos`` (:func:`demo_state_rows`), each
    network reading them as training and pre-training do (``frame_stacks``)."""
    rows = demo_state_rows(demos, states)
    columns = []
    for n in networks:
        pixels = demos.frame_stacks(rows, n.env.input_size, n.env.frame_stack)
        columns.append((n.label, saliency_maps(n.network, pixels)))
    data = demos.data
    labels = [f"ep {int(data['episode'][r])} step {int(data['step'][r])}" for r in rows]
    title = f"{demos.game}\n{DEFAULT_TITLE}"
    return plot_saliency_grid(columns, labels, action_meanings(demos.game), title=title)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m torchrl_saev.inspect", description=__doc__.split("\n\n")[1]
    )
    parser.add_argument(
        "checkpoints",
        nargs="+",
        help="checkpoints (.pt), run directories or published networks' short names",
    )
    parser.add_argument("--game", required=True, help="the game, e.g. Pong")
    parser.add_argument("--states", type=positive_int, default=8, help="demonstration states (8)")
    parser.add_argument("--out", type=Path, default=Path("inspect.png"), help="the PNG written")
    parser.add_argument("--labels", nargs="+", default=None, help="one column label each")
    add_loading_options(parser)
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.labels is not None and len(args.labels) != len(args.checkpoints):
        parser.error(f"{len(args.labels)} labels for {len(args.checkpoints)} checkpoints")
    return run_command("inspect", lambda: _inspect(args), verbose=args.verbose)


def _inspect(args: argparse.Namespace) -> int:
    import_captum()  # before loading anything, which may take minutes
    game = resolve_game(args.game)
    labels = args.labels or [None] * len(args.checkpoints)
    pairs = zip(args.checkpoints, labels, strict=True)
    networks = [load_network(path, game, label) for path, label in pairs]
    demos = load_demos(args, game)
    fig = inspect_networks(networks, demos, args.states)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
