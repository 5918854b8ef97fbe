"""The commander's condition monitors: each turns inputs with their simulation time into a flag.

- :class:`Datalink`: GCS heartbeats -> connection lost after COM_DL_LOSS_T (counted only
  after one was seen, as PX4's Commander::dataLinkCheck).
- :class:`Battery`: the simulator's BATTERY_STATUS -> PX4's warning level (BAT_*_THR),
  unhealthy when the reports stop for 5 s (batteryCheck.cpp); a battery that stops while
  armed counts as disconnected: warning CRITICAL, as PX4 does for a battery lost in flight.
- :class:`Persistent`: a condition that must hold for a time (COM_POS_FS_DELAY, SEC_FS_T).
- :class:`SectorWatch`: any loop violating Corollary 1 on its windowed coefficient.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..navigator.events import SEVERITY_CRITICAL, SEVERITY_EMERGENCY, SEVERITY_INFO, SEVERITY_WARNING
from . import actions as A

BATTERY_TIMEOUT_S = 5.0
"""PX4 batteryCheck.cpp: a battery not reported for this long is unhealthy."""



class Datalink:
    """PX4's GCS connection state: lost at boot, found by a GCS heartbeat, lost again after
    COM_DL_LOSS_T without one."""

    def __init__(self):
        self.last_heartbeat_s: float | None = None
        self.lost = True

    @property
    def failsafe_condition(self) -> bool:
        """Lost after having been seen (the failsafe flag; at boot nothing counts yet)."""
        return self.lost and self.last_heartbeat_s is not None

    def heartbeat(self, t_s: float, notices: list) -> None:
        if self.lost:
            self.lost = False
            if self.last_heartbeat_s is not None:
                notices.append((SEVERITY_INFO, "GCS connection regained"))
        self.last_heartbeat_s = t_s

    def update(self, t_s: float, timeout_s: float, notices: list) -> None:
        last = self.last_heartbeat_s
        if not self.lost and last is not None and t_s - last > timeout_s:
            self.lost = True
            notices.append((SEVERITY_WARNING, "Connection to ground station lost"))


class BatteryReading(NamedTuple):
    """One BATTERY_STATUS of the simulator, in SI units (None: not reported)."""

    voltage_V: float | None
    current_A: float | None
    consumed_mAh: float | None
    remaining: float | None             # state of charge, 0..1


def warning_level(remaining: float | None, low: float, critical: float, emergency: float) -> int:
    """PX4's Battery::determineWarning from the state of charge and BAT_*_THR."""
    if remaining is None:
        return A.WARNING_NONE
    if remaining < emergency:
        return A.WARNING_EMERGENCY
    if remaining < critical:
        return A.WARNING_CRITICAL
    if remaining < low:
        return A.WARNING_LOW
    return A.WARNING_NONE


class Battery:
    """The battery as the commander sees it (batteryCheck.cpp): present once reported,
    unhealthy when the reports stop for :data:`BATTERY_TIMEOUT_S`, a warning level that only
    rises while armed."""

    def __init__(self):
        self.reading: BatteryReading | None = None
        self.received_s: float | None = None
        self.warning = A.WARNING_NONE
        self.unhealthy = False
        self.disconnected = False
        self._connected_at_arming = False
        self._was_armed = False

    @property
    def present(self) -> bool:
        return self.reading is not None

    def report(self, t_s: float, reading: BatteryReading) -> None:
        self.reading, self.received_s = reading, t_s

    def update(self, t_s: float, armed: bool, low: float, critical: float, emergency: float,
               notices: list) -> None:
        received = self.received_s
        if received is None:                    # no battery (yet): nothing to watch
            self._was_armed = armed
            return
        fresh = t_s - received <= BATTERY_TIMEOUT_S
        if armed and not self._was_armed:
            self._connected_at_arming = fresh
        self._was_armed = armed
        worst = warning_level(self.reading.remaining, low, critical, emergency) if fresh else A.WARNING_NONE
        gone = armed and not fresh and self._connected_at_arming
        if gone:
            worst = A.WARNING_CRITICAL          # PX4: a battery disconnected in flight
            if not self.disconnected:
                notices.append((SEVERITY_EMERGENCY, "Battery 1 disconnected"))
        self.disconnected = gone
        self.warning = max(self.warning, worst) if armed else worst
        unhealthy = not fresh
        if unhealthy and not self.unhealthy:
            notices.append((SEVERITY_CRITICAL, "Battery unhealthy"))
        self.unhealthy = unhealthy


class Persistent:
    """True once a condition has held for ``hold_s`` without a break."""

    __slots__ = ("since_s", "active")

    def __init__(self):
        self.since_s: float | None = None
        self.active = False

    def update(self, t_s: float, condition: bool, hold_s: float) -> bool:
        if not condition:
            self.since_s, self.active = None, False
        else:
            if self.since_s is None:
                self.since_s = t_s
            self.active = t_s - self.since_s >= hold_s
        return self.active


class SectorWatch:
    """Corollary 1 on each loop's windowed coefficient a_w (the monitor's forgetting sums):
    violated when k <= 0, or a_w < 0 and -k a_w >= 1. Reads the estimates' sums directly
    (four loops, a few float operations a step)."""

    def __init__(self, estimates=(), gains=()):
        self.estimates = list(estimates)        # SectorEstimate objects, in Loop order
        self.gains = list(gains)                # k of each loop, same order
        self.violated_loops = 0                 # bit i: loop i violated now

    def update(self) -> bool:
        bits = 0
        for i, (est, k) in enumerate(zip(self.estimates, self.gains)):
            xx = est.xx_w
            if xx > est.eps_min:
                a = est.yx_w / xx
                if k <= 0.0 or (a < 0.0 and -k * a >= 1.0):
                    bits |= 1 << i
        self.violated_loops = bits
        return bits != 0


def finite_or_none(value: float, scale: float = 1.0, unknown=None) -> float | None:
    """A wire value in SI units, None for the wire's "unknown" marker or a non-finite one."""
    if value == unknown or not math.isfinite(value):
        return None
    return value * scale
