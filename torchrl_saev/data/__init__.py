"""Human demonstrations: reading, checking, caching and downloading them."""

from torchrl_saev.data.cache import DemoEpisode
from torchrl_saev.data.download import DEFAULT_URL, DownloadError, download_demos
from torchrl_saev.data.errors import DemoDataError
from torchrl_saev.data.human_demos import PAPER_EPISODES, AtariHumanDemos, default_cache_dir
from torchrl_saev.data.layout import DemoRecord, default_root, game_folder, read_demo_db
from torchrl_saev.data.selection import demo_episodes
from torchrl_saev.data.unpickler import UnsafePickleError, safe_load_pickle

__all__ = [
    "DEFAULT_URL",
    "PAPER_EPISODES",
    "AtariHumanDemos",
    "DemoDataError",
    "DemoEpisode",
    "DemoRecord",
    "DownloadError",
    "UnsafePickleError",
    "default_cache_dir",
    "default_root",
    "demo_episodes",
    "download_demos",
    "game_folder",
    "read_demo_db",
    "safe_load_pickle",
]
