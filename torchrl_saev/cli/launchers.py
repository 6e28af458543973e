"""The cluster launchers of ``conf/hydra/launcher/`` and the extras that provide them."""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence

_SUBMITIT = ("hydra_plugins.hydra_submitit_launcher", "slurm")
_RAY = ("hydra_plugins.hydra_ray_launcher", "ray")
#: launcher (our presets and the plugins' own) -> (the Hydra plugin's module, the extra
#: of pyproject.toml installing it)
LAUNCHERS = {
    "slurm": _SUBMITIT,
    "local": _SUBMITIT,
    "submitit_slurm": _SUBMITIT,
    "submitit_local": _SUBMITIT,
    "ray_cluster": _RAY,
    "ray": _RAY,
}


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # its parent package is missing too
        return False


def launcher_problem(argv: Sequence[str]) -> str | None:
    """Why the ``hydra/launcher=<preset>`` of the command line ``argv`` cannot launch, or
    ``None``. Hydra's own message for a missing plugin names a config group, not what to
    install."""
    for arg in argv:
        if arg.startswith("hydra/launcher="):
            preset = arg.split("=", 1)[1]
            if preset in LAUNCHERS and not _installed(LAUNCHERS[preset][0]):
                module, extra = LAUNCHERS[preset]
                return (
                    f"hydra/launcher={preset} needs {module.split('.')[-1]}: "
                    f"pip install -e '.[{extra}]' (or pip install 'torchrl_saev[{extra}]')"
                )
    return None
