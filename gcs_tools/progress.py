"""A one-line progress indicator on stderr (stdout stays clean for machine-readable output).

Shown only when stderr is a terminal: the line is redrawn in place (at most 10
times a second) and replaced by a one-line summary when done, or erased if the
operation fails, so an error stays the only line. Piped or captured stderr gets
nothing, so scripts see exactly one line for an error.
"""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, label: str, total: float | None = None, enabled: bool = True, stream=None):
        self.label, self.total = label, total
        self.stream = stream or sys.stderr
        self.enabled = enabled and bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = -1.0
        self._t0 = time.monotonic()
        self.update(0)

    def update(self, value: float) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < 0.1:
            return
        self._last = now
        pct = f" {100.0 * min(value / self.total, 1.0):3.0f}%" if self.total else ""
        self.stream.write(f"\r\x1b[K{self.label} ...{pct}")
        self.stream.flush()

    def done(self, note: str = "") -> None:
        if self.enabled:
            elapsed = time.monotonic() - self._t0
            self.stream.write(f"\r\x1b[K{self.label}: done in {elapsed:.1f} s" + (f" ({note})" if note else "") + "\n")
            self.stream.flush()

    def abort(self) -> None:
        """Erase the line (an error message follows)."""
        if self.enabled:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
