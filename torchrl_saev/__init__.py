"""torchrl_saev: pre-training A3C on non-expert human demonstrations, built on TorchRL."""

import torchrl_saev.game_settings  # noqa: F401  (registers the configs' saev.per_game resolver)
from torchrl_saev.optim import RMSpropTF

__all__ = ["RMSpropTF", "__version__"]

__version__ = "0.1.0"
