"""torchrl_saev: pre-training A3C on non-expert human demonstrations, built on TorchRL."""

from importlib.metadata import PackageNotFoundError, version

import torchrl_saev.settings.per_game  # noqa: F401  (registers the configs' saev.per_game resolver)
from torchrl_saev.optim import RMSpropTF

__all__ = ["RMSpropTF", "__version__"]

try:
    __version__ = version("torchrl_saev")
except PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0+unknown"
