"""How the batch kernel is compiled: numba, IEEE division (no ZeroDivisionError checks), cached.

The kernel calls the simulator's compiled functions (:mod:`sim.rotor`, :mod:`sim.attitude`,
:mod:`sim.physics`, :mod:`sim.period`, ...), which numba compiles into the kernel's own
cache entries. numba keys a cache on the decorated function's own file only, so an edit to
the simulator would leave a stale kernel: :func:`_drop_stale_cache` removes this package's
cache files whenever the source of this package or of the simulator changes.

Without numba (not installed, or ``SECTORPILOT_NO_NUMBA=1``) there is no batch kernel:
:data:`AVAILABLE` is False and a campaign flies each flight with
:func:`verification.run.run_verification` instead.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from sim._jit import numba

AVAILABLE = numba is not None
"""True when the batch kernel can be compiled."""

_HERE = Path(__file__).resolve().parent
_SIM = _HERE.parent.parent / "sim"


def _drop_stale_cache() -> None:
    digest = hashlib.sha256()
    for path in sorted([*_HERE.glob("*.py"), *_SIM.glob("*.py")]):
        digest.update(path.name.encode() + path.read_bytes())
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


if AVAILABLE:
    _drop_stale_cache()

    def kernel(fn):
        """Compile a batch-kernel function. ``error_model="numpy"``: a float division by zero
        gives inf/NaN as in IEEE arithmetic instead of a check on every division (which would
        keep the loops over vehicles from vectorising); nothing else differs."""
        return numba.njit(cache=True, error_model="numpy", nogil=True)(fn)

    def inline(fn):
        """A small kernel function inlined into its callers (numba IR inlining): a call into
        another compiled function is not inlined by LLVM and keeps a loop from vectorising."""
        return numba.njit(cache=True, error_model="numpy", nogil=True, inline="always")(fn)
else:
    def kernel(fn):
        return fn

    inline = kernel
