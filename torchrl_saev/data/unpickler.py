"""Loading the demonstrations' ``.pkl`` files without letting them run code.

A pickle can name any importable callable and have :mod:`pickle` call it, so a
``.pkl`` downloaded from elsewhere is only opened with an unpickler whose
``find_class`` admits the globals a numpy array needs and nothing else. Plain
Python values (dict, list, tuple, str, bytes, numbers, bool, None) need no
global at all.
"""

from __future__ import annotations

import builtins
import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from torchrl_saev.data.errors import DemoDataError

try:
    from numpy._core import multiarray
except ImportError:  # numpy < 2
    from numpy.core import multiarray

# numpy >= 2 moved numpy.core to numpy._core; files pickled under either name load.
_NUMPY_GLOBALS = {
    ("numpy.core.multiarray", "_reconstruct"): multiarray._reconstruct,
    ("numpy._core.multiarray", "_reconstruct"): multiarray._reconstruct,
    ("numpy.core.multiarray", "scalar"): multiarray.scalar,
    ("numpy._core.multiarray", "scalar"): multiarray.scalar,
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
}
_PLAIN_GLOBALS = {
    ("builtins", name): getattr(builtins, name)
    for name in ("set", "frozenset", "bytearray", "complex", "slice", "range")
}
ALLOWED_GLOBALS: dict[tuple[str, str], Any] = {**_NUMPY_GLOBALS, **_PLAIN_GLOBALS}


class UnsafePickleError(DemoDataError, pickle.UnpicklingError):
    """A pickle asked for a global outside :data:`ALLOWED_GLOBALS`; nothing was run."""


class _RestrictedUnpickler(pickle.Unpickler):
    def __init__(self, file, path: Path) -> None:
        super().__init__(file)
        self._path = path

    def find_class(self, module: str, name: str) -> Any:
        try:
            return ALLOWED_GLOBALS[(module, name)]
        except KeyError:
            raise UnsafePickleError(
                f"{self._path}: refusing to unpickle global {module}.{name}; only numpy arrays "
                "and plain Python values are allowed"
            ) from None


def safe_load_pickle(path: str | os.PathLike) -> Any:
    """Unpickles ``path`` admitting only numpy arrays and plain Python values.

    Raises:
        UnsafePickleError: the file names any other global (``os.system``, ``builtins.eval``...).
        DemoDataError: the file is missing or not a readable pickle.

    Examples:
        >>> import pickle, tempfile, numpy as np
        >>> from pathlib import Path
        >>> path = Path(tempfile.mkdtemp()) / "memory.pkl"
        >>> _ = path.write_bytes(pickle.dumps({"actions": np.arange(3, dtype=np.uint8)}))
        >>> safe_load_pickle(path)["actions"]
        array([0, 1, 2], dtype=uint8)
    """
    path = Path(path)
    if not path.is_file():
        raise DemoDataError(f"{path}: file missing")
    with path.open("rb") as f:
        try:
            return _RestrictedUnpickler(f, path).load()
        except UnsafePickleError:
            raise
        except Exception as err:  # pickle raises many types on a torn file
            raise DemoDataError(f"{path}: not a readable pickle ({err})") from err
