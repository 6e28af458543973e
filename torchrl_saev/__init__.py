"""torchrl_saev: pre-training A3C on non-expert human demonstrations, built on TorchRL."""

__version__ = "0.1.0"
