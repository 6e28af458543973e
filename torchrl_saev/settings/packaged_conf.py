"""Where the Hydra configs are: the package ``torchrl_saev.conf`` (the repository's
``conf/``, mapped into the package at build time), so that the commands work from a wheel
as from a checkout."""

from __future__ import annotations

from importlib.resources import files

from torchrl_saev.settings.schema import register_schemas

CONF_PACKAGE = "torchrl_saev.conf"
# Hydra's search path for a package's files: what the entry points' @hydra.main read
CONFIG_PATH = f"pkg://{CONF_PACKAGE}"

# the files of conf/ start from these: they must be in the ConfigStore before a compose
register_schemas()


def conf_dir() -> str:
    """The installed configs' directory, for ``hydra.initialize_config_dir``."""
    return str(files(CONF_PACKAGE))
