"""How the physics kernel runs: compiled by numba if it is installed, else plain Python.

The kernel functions (``attitude``, ``rotor``, ``aero``, ``dynamics``, ``ground``,
``integrate``, ``physics``) are written once, in scalar style, on flat float
vectors. :func:`kernel` compiles them with ``numba.njit(cache=True)`` when numba
can be imported, and returns them unchanged otherwise. The only difference
between the two paths is the vector type: float64 ndarrays for numba, Python
lists for the fallback (indexing a list is ~5x faster than indexing an ndarray
from interpreted code). Create kernel vectors with :func:`vector`, :func:`from_numpy` and
:func:`zeros`, and read them back with :func:`to_list`.

Set ``SECTORPILOT_NO_NUMBA=1`` to force the plain-Python path.

numba keys its on-disk cache on the decorated function's own file only, so an
edit to a kernel function in another module would leave a stale compiled caller.
:func:`_drop_stale_cache` removes this package's numba cache files whenever the
combined source of the kernel modules changes.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

__all__ = ["NUMBA", "kernel", "vector", "from_numpy", "to_list", "zeros"]

_KERNEL_MODULES = ("attitude", "rotor", "aero", "dynamics", "ground", "integrate", "physics",
                   "period", "measurement", "digital", "state", "params", "_jit")
_HERE = Path(__file__).resolve().parent


def _import_numba():
    if os.environ.get("SECTORPILOT_NO_NUMBA", "") not in ("", "0"):
        return None
    try:
        import numba
    except ImportError:
        return None
    return numba


def _drop_stale_cache() -> None:
    """Delete ``sim/__pycache__/*.nbi|*.nbc`` if any kernel source changed."""
    digest = hashlib.sha256()
    for name in _KERNEL_MODULES:
        digest.update((_HERE / f"{name}.py").read_bytes())
    cache = _HERE / "__pycache__"
    stamp = cache / "numba-kernel.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        cache.mkdir(exist_ok=True)
        for stale in (*cache.glob("*.nbi"), *cache.glob("*.nbc")):
            stale.unlink(missing_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        pass  # read-only install: numba then caches in its user-wide directory


numba = _import_numba()
NUMBA = numba is not None
"""True when the kernel is compiled with numba."""

if NUMBA:
    _drop_stale_cache()

    def kernel(fn):
        """Compile a kernel function (IEEE semantics: no fastmath)."""
        return numba.njit(cache=True)(fn)

    def vector(values) -> np.ndarray:
        """A new kernel vector (float64 ndarray) holding ``values``."""
        return np.array(values, dtype=np.float64)

    def from_numpy(a: np.ndarray) -> np.ndarray:
        """A float64 ndarray as a kernel vector (no copy)."""
        return a

    def to_list(v: np.ndarray) -> list:
        """A kernel vector as a list of Python floats."""
        return v.tolist()

    @kernel
    def zeros(n):
        """A new kernel vector of ``n`` zeros."""
        return np.zeros(n)
else:
    def kernel(fn):
        """The plain-Python fallback: the function itself."""
        return fn

    def vector(values) -> list:
        """A new kernel vector (list of floats) holding ``values``."""
        return [float(v) for v in values]

    def from_numpy(a: np.ndarray) -> list:
        """A float64 ndarray as a kernel vector (a list of floats)."""
        return a.tolist()

    def to_list(v: list) -> list:
        """A kernel vector as a list of Python floats (the list itself)."""
        return v

    def zeros(n):
        """A new kernel vector of ``n`` zeros."""
        return [0.0] * n
