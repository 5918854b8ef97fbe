"""MAV_CMD_INJECT_FAILURE on the autopilot side: what is allowed, and what is injected now.

The world fails in the simulator (``mavkit.failures`` lists what it models); the autopilot
gates the command with SYS_FAILURE_EN, answers it at once, forwards the accepted ones to
the simulator and remembers them for display (FAILSAFE_STATUS, ``sectorpilot status``).
Two units are the autopilot's own: FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL (the ground-station
links go silent both ways) and FAILURE_UNIT_SYSTEM_RC_SIGNAL (manual-control input ignored).
"""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

from mavkit import failures as world

UNIT_RC_SIGNAL, UNIT_MAVLINK_SIGNAL = 104, 105     # FAILURE_UNIT_SYSTEM_RC_SIGNAL, _MAVLINK_SIGNAL
TYPE_OK, TYPE_OFF = world.OK, world.OFF
LOCAL_UNITS = frozenset({UNIT_RC_SIGNAL, UNIT_MAVLINK_SIGNAL})
"""The autopilot's own units (its links): OK and OFF, instance 0 or 1."""


class Verdict(enum.Enum):
    ACCEPTED = "accepted"
    DENIED = "denied"               # SYS_FAILURE_EN is 0 (PX4's answer)
    UNSUPPORTED = "unsupported"     # not a failure anyone models (unit, type or instance)


class Failure(NamedTuple):
    unit: int           # FAILURE_UNIT
    type: int           # FAILURE_TYPE
    instance: int       # 0 = all, else 1-based

    @property
    def label(self) -> str:
        unit = world.UNIT_NAMES.get(self.unit, str(self.unit))
        kind = world.TYPE_NAMES.get(self.type, str(self.type))
        return f"{unit}{'' if self.instance == 0 else f' {self.instance}'} {kind}"


def parse(p1: float, p2: float, p3: float) -> Failure | None:
    """param1..3 of MAV_CMD_INJECT_FAILURE, or None if they are no whole numbers."""
    values = (p1, p2, p3)
    if not all(math.isfinite(v) and v == int(v) and 0 <= v <= 255 for v in values):
        return None
    return Failure(*(int(v) for v in values))


class InjectedFailures:
    """The failures in force, as injected (OK of a unit clears it: one instance, or all)."""

    def __init__(self):
        self._by_key: dict[tuple[int, int], int] = {}

    def verdict(self, failure: Failure, enabled: bool) -> Verdict:
        if not enabled:
            return Verdict.DENIED
        unit, kind, instance = failure
        if unit in LOCAL_UNITS:
            supported = kind in (TYPE_OK, TYPE_OFF) and instance <= 1
        else:
            supported = world.simulated(unit, kind, instance)
        return Verdict.ACCEPTED if supported else Verdict.UNSUPPORTED

    def apply(self, failure: Failure) -> None:
        unit, instance = failure.unit, failure.instance
        if failure.type == TYPE_OK:
            for key in [k for k in self._by_key if k[0] == unit and (instance == 0 or k[1] == instance)]:
                del self._by_key[key]
            return
        if instance == 0:                       # all instances: replaces the single ones
            for key in [k for k in self._by_key if k[0] == unit]:
                del self._by_key[key]
        self._by_key[(unit, instance)] = failure.type

    def active(self, unit: int, instance: int | None = None) -> int:
        """The FAILURE_TYPE in force for ``unit`` (any instance, or this one), 0 = OK."""
        for (u, i), kind in self._by_key.items():
            if u == unit and (instance is None or i in (0, instance)):
                return kind
        return TYPE_OK

    def all(self) -> list[Failure]:
        return [Failure(u, kind, i) for (u, i), kind in sorted(self._by_key.items())]

    def clear(self) -> None:
        self._by_key.clear()

    def __len__(self) -> int:
        return len(self._by_key)
