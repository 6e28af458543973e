"""Optimizers the paper's TensorFlow code relies on, in PyTorch."""

from torchrl_saev.optim.rmsprop_tf import RMSpropTF

__all__ = ["RMSpropTF"]
