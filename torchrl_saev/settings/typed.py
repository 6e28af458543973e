"""The composed config as the library's typed objects, made once by each command.

The library's classes take small frozen dataclasses, not Hydra's ``DictConfig``; the
entry points (``torchrl_saev.train``, ``torchrl_saev.pretrain``) turn their config into a
:class:`~torchrl_saev.settings.schema.RunSettings` with :func:`typed_settings`
(``OmegaConf.to_object`` on the schema). A library user builds the dataclasses directly.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from torchrl_saev.pretraining.config import PretrainSettings
from torchrl_saev.settings.schema import (
    AlgoSettings,
    RunSettings,
    SILAlgoSettings,
    TransferSettings,
    writable,
)


class ConfigError(ValueError):
    """A config that does not hold what the schema needs: an unknown key or a wrong type."""


#: values that configs stored before their key existed were run with, where the
#: schema's default (the paper's) differs
STORED_BEFORE = {("pretrain", "reconstruction_reduction"): "sum"}


def typed_settings(config: Mapping[str, Any]) -> RunSettings:
    """``config`` as the typed tree of the schema: Hydra's composed config, or one stored
    in a run directory (``config.yaml``, a checkpoint), whose groups are typed by what
    they hold (an algo with SIL enabled is a ``SILAlgoSettings``) and whose keys added
    since it was written take the schema's defaults (:data:`STORED_BEFORE` where the
    run used another value). An unknown key or a value of the wrong type is a
    :class:`ConfigError` naming its full key."""
    plain = _plain(config)
    for (group, key), value in STORED_BEFORE.items():
        if isinstance(plain.get(group), dict):
            plain[group].setdefault(key, value)
    schema = writable(RunSettings)
    sil = isinstance(plain.get("algo"), dict) and bool(
        (plain["algo"].get("sil") or {}).get("enabled")
    )
    schema.algo = writable(SILAlgoSettings if sil else AlgoSettings)
    schema.pretrain = writable(PretrainSettings)
    schema.transfer = writable(TransferSettings)
    try:
        return OmegaConf.to_object(OmegaConf.merge(schema, plain))
    except OmegaConfBaseException as err:
        raise ConfigError(_one_line(err)) from None


def _plain(config: Mapping[str, Any]) -> dict[str, Any]:
    """A resolved copy; Hydra's own node (``return_hydra_config``) is not a setting."""
    if isinstance(config, DictConfig):
        plain = OmegaConf.to_container(config, resolve=True)
    else:
        plain = copy.deepcopy(dict(config))
    plain.pop("hydra", None)
    return plain


def _one_line(err: OmegaConfBaseException) -> str:
    message = str(err).splitlines()[0]
    key = getattr(err, "full_key", None)
    return f"{key}: {message}" if key else message
