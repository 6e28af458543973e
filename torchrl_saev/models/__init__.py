"""Networks of the paper, as TorchRL modules."""

from torchrl_saev.models.a3c import (
    LAYER_NAMES,
    TRUNK_LAYERS,
    A3CModules,
    A3CNetwork,
    A3CTrunk,
    make_a3c_modules,
)
from torchrl_saev.models.decoder import A3CDecoder, make_decoder

__all__ = [
    "A3CDecoder",
    "make_decoder",
    "LAYER_NAMES",
    "TRUNK_LAYERS",
    "A3CModules",
    "A3CNetwork",
    "A3CTrunk",
    "make_a3c_modules",
]
