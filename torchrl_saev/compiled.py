"""Functions run through ``torch.compile`` where it works, eagerly where it does not."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import torch

log = logging.getLogger(__name__)


class CompiledFunction:
    """``fn`` compiled by ``torch.compile``, falling back to ``fn`` itself (with a
    warning naming it) the first time the compiled version fails, e.g. on a machine
    without a C++ compiler. An error of ``fn`` itself is raised by the eager call.

    Examples:
        >>> import torch
        >>> double = CompiledFunction(lambda x: 2 * x, "double")
        >>> double(torch.ones(2))
        tensor([2., 2.])
    """

    def __init__(self, fn: Callable[..., Any], name: str):
        self.fn = fn
        self.name = name
        self._compiled: Callable[..., Any] | None = torch.compile(fn)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if self._compiled is not None:
            try:
                return self._compiled(*args, **kwargs)
            except Exception as err:  # torch.compile raises many types; eager is always right
                log.warning("compiling %s failed (%s); running it eagerly", self.name, err)
                self._compiled = None
        return self.fn(*args, **kwargs)
