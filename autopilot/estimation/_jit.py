"""Compile the filter's kernels with numba when it can be imported, else run them as numpy.

The kernels (:mod:`autopilot.estimation.kernel`) are written once in numpy array style,
which numba compiles (``njit(cache=True)``, IEEE semantics) and plain numpy runs
unchanged: the same numbers either way, about 8x faster compiled
(``docs/estimation.md``). They all live in one module, so numba's per-file cache cannot
go stale. ``SECTORPILOT_NO_NUMBA=1`` forces numpy, as for the simulator's kernel.
"""

from __future__ import annotations

import os

__all__ = ["NUMBA", "kernel"]


def _import_numba():
    if os.environ.get("SECTORPILOT_NO_NUMBA", "") not in ("", "0"):
        return None
    try:
        import numba
    except ImportError:
        return None
    return numba


_numba = _import_numba()
NUMBA = _numba is not None
"""True when the kernels are compiled."""


def kernel(fn):
    """``numba.njit(cache=True)(fn)``, or ``fn`` itself without numba."""
    return _numba.njit(cache=True)(fn) if NUMBA else fn
