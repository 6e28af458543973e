"""Typed configuration objects built from plain mappings (Hydra's, once resolved).

The library's classes take small frozen dataclasses, not Hydra's ``DictConfig``;
only the entry points (``torchrl_saev.train``, ``torchrl_saev.pretrain``) turn the
composed config into them with :func:`from_mapping`, as structured configs do in
TorchRL's and hydra-zen's examples. A library user builds the dataclasses directly.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


class ConfigError(ValueError):
    """A mapping that does not hold what a config dataclass needs."""


def _convert(value: Any, hint: Any, key: str) -> Any:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        (hint,) = [o for o in options if o is not type(None)]
        origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{key}: expected a mapping for {hint.__name__}, got {value!r}")
        return from_mapping(hint, value, prefix=f"{key}.")
    if origin is tuple:
        args = typing.get_args(hint)
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else None
        hints = [item] * len(value) if item is not None else list(args)
        if len(hints) != len(value):
            raise ConfigError(f"{key}={value!r}: expected {len(hints)} values")
        pairs = enumerate(zip(value, hints, strict=True))
        return tuple(_convert(v, h, f"{key}[{i}]") for i, (v, h) in pairs)
    if origin is dict or hint is Any:
        return value
    if hint in (int, float, str, bool):
        # the settings checks name a wrong type first; this keeps 1 and 1.0 one value
        return hint(value)
    return value


def from_mapping(cls: type[T], mapping: Mapping[str, Any], *, prefix: str = "") -> T:
    """``cls(**...)`` from the entries of ``mapping`` named like ``cls``'s fields.

    Values are converted to the fields' types (nested dataclasses recursively,
    tuples from lists); entries that are not fields are ignored (a config group
    holds names and labels for humans too); a field without a default that the
    mapping lacks is a :class:`ConfigError` naming ``<prefix><field>``.
    """
    hints = typing.get_type_hints(cls)
    values = {}
    for field in dataclasses.fields(cls):
        key = f"{prefix}{field.name}"
        if field.name in mapping:
            values[field.name] = _convert(mapping[field.name], hints[field.name], key)
        elif field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{key} is missing (needed by {cls.__name__})")
    return cls(**values)
