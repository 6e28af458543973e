"""Pre-training on human demonstrations ([SL], [SL+V], [SL+V+AE], [AE]) and its cache.

Build a :class:`PretrainJob` and call :func:`run_pretraining` (cached) or
:func:`pretrain` (always trains); ``python -m torchrl_saev.pretrain`` does both from
Hydra's config.
"""

from torchrl_saev.pretraining.cache import (
    CACHE_ENV,
    cache_path,
    checkpoint_problem,
    default_cache_dir,
    run_pretraining,
)
from torchrl_saev.pretraining.config import (
    DemoSource,
    PretrainJob,
    PretrainSettings,
    settings_problems,
)
from torchrl_saev.pretraining.data import DemoData, build_data, make_sampler
from torchrl_saev.pretraining.loop import (
    Pretrainer,
    build_pretrainer,
    evaluate,
    pretrain,
    update_step,
)

__all__ = [
    "CACHE_ENV",
    "DemoData",
    "DemoSource",
    "PretrainJob",
    "PretrainSettings",
    "Pretrainer",
    "build_data",
    "build_pretrainer",
    "cache_path",
    "checkpoint_problem",
    "default_cache_dir",
    "evaluate",
    "make_sampler",
    "pretrain",
    "run_pretraining",
    "settings_problems",
    "update_step",
]
