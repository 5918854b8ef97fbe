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
    :attr:`late` counts the steps ready more than one step period (``period_s`` of
    simulation time, in wall time at this speed) after they were due: a real-time
    run that fell behind (``docs/sitl.md``, Fleet).
    """

    def __init__(self, speed: float, clock=time.monotonic, sleep=time.sleep, period_s: float = math.inf):
        if not (math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"speed must be a positive number, got {speed!r}")
        self.speed, self._clock, self._sleep = float(speed), clock, sleep
        self._wall0_s = self._sim0_s = 0.0
        self._late_after_s = period_s / self.speed
        self.late = 0

    def start(self, sim_time_s: float, wall_s: float | None = None) -> None:
        """Set the baseline: ``sim_time_s`` now (or at the wall time ``wall_s``, to share
        another schedule's phase)."""
        self._wall0_s, self._sim0_s = self._clock() if wall_s is None else wall_s, sim_time_s

    def pace(self, sim_time_s: float) -> None:
        """Wait until the wall clock allows ``sim_time_s``."""
        due_s = self.due(sim_time_s)
        now_s = self._clock()
        if now_s < due_s:
            self._sleep(due_s - now_s)

    def due(self, sim_time_s: float) -> float:
        """The wall time at which ``sim_time_s`` is allowed (never sleeps): now if behind,
        counting a late step, and moving the baseline when more than :data:`MAX_LAG_S`."""
        due_s = self._wall0_s + (sim_time_s - self._sim0_s) / self.speed
        now_s = self._clock()
        if now_s - due_s > self._late_after_s:
            self.late += 1
        if now_s - due_s > MAX_LAG_S:
            self._wall0_s, self._sim0_s = now_s, sim_time_s
            return now_s
        return due_s
