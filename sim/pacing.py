"""Real-time pacing of the lockstep loop (``--speed N``)."""

from __future__ import annotations

import math
import time

__all__ = ["Pacer", "MAX_LAG_S"]

MAX_LAG_S = 0.25
"""Wall seconds behind schedule after which the schedule restarts from now: a stall
(a silent autopilot) is not followed by a burst to catch up."""


class Pacer:
    """Keeps sim time at most ``speed`` x the wall time since :meth:`start`.

    :meth:`pace` sleeps while the simulation is ahead and never when it is behind;
    more than :data:`MAX_LAG_S` behind, the baseline moves to (now, sim time).
    """

    def __init__(self, speed: float, clock=time.monotonic, sleep=time.sleep):
        if not (math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"speed must be a positive number, got {speed!r}")
        self.speed, self._clock, self._sleep = float(speed), clock, sleep
        self._wall0_s = self._sim0_s = 0.0

    def start(self, sim_time_s: float) -> None:
        """Set the baseline: ``sim_time_s`` now."""
        self._wall0_s, self._sim0_s = self._clock(), sim_time_s

    def pace(self, sim_time_s: float) -> None:
        """Wait until the wall clock allows ``sim_time_s``."""
        due_s = self._wall0_s + (sim_time_s - self._sim0_s) / self.speed
        now_s = self._clock()
        if now_s < due_s:
            self._sleep(due_s - now_s)
        elif now_s - due_s > MAX_LAG_S:
            self._wall0_s, self._sim0_s = now_s, sim_time_s
