"""Seeded random streams drawn in blocks (one generator call per few thousand samples).

numpy's ``Generator.standard_normal`` fills its output sequentially, so drawing
a block and handing out slices gives exactly the same numbers as drawing each
slice separately: the block size changes the speed, never the values.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NormalStream"]


class NormalStream:
    """Standard normal samples from ``rng``, handed out ``n`` at a time."""

    def __init__(self, rng: np.random.Generator, block: int = 4096):
        self._rng, self._block = rng, block
        self._buffer = np.empty(0)
        self._next = 0

    def take(self, n: int) -> np.ndarray:
        """The next ``n`` samples (a view into the block: do not modify)."""
        if self._next + n > len(self._buffer):
            rest = self._buffer[self._next:]
            self._buffer = np.concatenate((rest, self._rng.standard_normal(max(n, self._block))))
            self._next = 0
        out = self._buffer[self._next:self._next + n]
        self._next += n
        return out
