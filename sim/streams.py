"""Seeded random streams drawn in blocks (one generator call per few thousand samples).

numpy's ``Generator.standard_normal`` fills its output sequentially, so drawing
a block and handing out slices gives exactly the same numbers as drawing each
slice separately: the block size changes the speed, never the values.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NormalStream", "NormalList"]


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


class NormalList:
    """:class:`NormalStream` as Python floats: the same numbers from the same generator calls
    (blocks of ``max(n, block)``), kept as a list so that a sensor reads its few samples a
    step by index, without a numpy slice and a ``tolist`` per step.

    ``buffer[next:]`` are the samples not yet taken; a reader takes ``n`` with::

        i = s.next
        if i + n > len(s.buffer):
            i = s.refill(n)
        s.next = i + n          # then reads s.buffer[i], ..., s.buffer[i + n - 1]
    """

    def __init__(self, rng: np.random.Generator, block: int = 4096):
        self._rng, self._block = rng, block
        self.buffer: list[float] = []
        self.next = 0

    def refill(self, n: int) -> int:
        """Draw the next block after the samples not yet taken; returns the new ``next`` (0)."""
        self.buffer = self.buffer[self.next:] + self._rng.standard_normal(max(n, self._block)).tolist()
        self.next = 0
        return 0

    def take(self, n: int) -> list[float]:
        """The next ``n`` samples as a new list."""
        i = self.next
        if i + n > len(self.buffer):
            i = self.refill(n)
        self.next = i + n
        return self.buffer[i:i + n]
