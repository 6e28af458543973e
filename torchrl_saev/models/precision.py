"""The learners' arithmetic: fp32 (the paper's) or bf16 autocast where the hardware has it.

With ``precision=bf16`` the learners (A3C, SIL, pre-training) run their forward pass
under :func:`torch.autocast` with ``torch.bfloat16``: the convolutions and matrix products
of the trunk (and the decoder) in bf16, while the weights, their gradients and the
optimizer's state stay fp32. The heads fc2 and fc3 are :class:`FullPrecisionLinear`, so
the logits and values, and everything the losses compute from them (log-softmax,
advantages, h and h^-1 of the transformed Bellman targets), keep fp32. The actors and the
testing player run fp32 whatever the setting.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from contextlib import AbstractContextManager

import torch
from torch import nn

PRECISIONS = ("fp32", "bf16")

#: the CPU features with which bf16 products are native rather than emulated (slower
#: than fp32); ``torch.cpu.get_capabilities()`` names them
CPU_BF16_FEATURES = ("avx512_bf16", "amx_bf16")


class FullPrecisionLinear(nn.Linear):
    """An :class:`~torch.nn.Linear` that computes in fp32 inside an autocast region, so a
    head's outputs keep fp32 whatever the trunk before it ran in. Outside one it is
    ``nn.Linear`` itself, with the same ``state_dict``.

    Examples:
        >>> import torch
        >>> head = FullPrecisionLinear(4, 2)
        >>> with torch.autocast("cpu", dtype=torch.bfloat16):
        ...     head(torch.ones(1, 4, dtype=torch.bfloat16)).dtype
        torch.float32
    """

    def forward(self, input: torch.Tensor) -> torch.Tensor:
        device_type = input.device.type
        if not torch.is_autocast_enabled(device_type):
            return super().forward(input)
        with torch.autocast(device_type, enabled=False):
            return super().forward(input.float())


def precision_autocast(
    precision: str, device: torch.device | str
) -> Callable[[], AbstractContextManager]:
    """A factory of the context a learner's forward runs in on ``device``: bf16
    autocast for ``"bf16"``, nothing for ``"fp32"``."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision={precision!r}; expected one of {PRECISIONS}")
    if precision == "fp32":
        return contextlib.nullcontext
    device_type = torch.device(device).type
    return lambda: torch.autocast(device_type, dtype=torch.bfloat16)


def precision_problem(key: str, precision: object, device: object) -> str | None:
    """Why ``precision`` cannot run the learners on ``device`` on this machine, if so:
    bf16 where the device has no bf16 arithmetic (emulated, it is slower than fp32).
    Whether the value is one of :data:`PRECISIONS` is the settings' own check."""
    if precision != "bf16":
        return None
    device_type = torch.device(str(device)).type
    if device_type == "cpu":
        capabilities = torch.cpu.get_capabilities()
        if not any(capabilities.get(feature) for feature in CPU_BF16_FEATURES):
            name = capabilities.get("cpu_name") or "this CPU"
            return (
                f"{key}=bf16: {name} has no bf16 units ({' or '.join(CPU_BF16_FEATURES)}), "
                f"so bf16 would run slower than fp32; use {key}=fp32"
            )
        return None
    if device_type == "cuda":
        # no CUDA device at all is the device's own problem (checks.device_problem)
        if torch.cuda.is_available() and not torch.cuda.is_bf16_supported(
            including_emulation=False
        ):
            return f"{key}=bf16: {torch.cuda.get_device_name()} has no native bf16; use {key}=fp32"
        return None
    return f"{key}=bf16: on {device_type} only fp32 is supported; use {key}=fp32"
