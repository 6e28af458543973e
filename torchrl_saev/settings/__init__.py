"""The commands' settings: their schema in Hydra's ConfigStore (``schema``), checked
before any work (``checks``), reported in one :class:`SettingsError` (``errors``),
turned into the library's typed objects (``typed``),
the per-game values of the configs (``per_game``), where the configs are
(``packaged_conf``) and where a user's caches go (``user_cache``)."""

from torchrl_saev.settings.errors import SettingsError

__all__ = ["SettingsError"]
