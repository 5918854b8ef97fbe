"""The failures the simulator models, shared by both ends of the HIL link.

MAV_CMD_INJECT_FAILURE (420) names a failure by FAILURE_UNIT (param1),
FAILURE_TYPE (param2) and instance (param3: 0 = all, else 1-based), with the
numbers of MAVLink's ``common.xml`` (every dialect includes it). The world fails
in the simulator: :data:`SIMULATED` is what it models, so that the autopilot can
answer a ground station UNSUPPORTED at once for the rest, without waiting for
the simulator (docs/hil-link.md, *Failures*).

:func:`parse_failure` reads the command-line form ``UNIT:INSTANCE:TYPE[@TIME_S]``
(``python -m sim --fail motor:1:off@30``), with PX4's names for units and types
(those of its ``failure`` shell command: ``gyro``, ``gps``, ``motor``, ``off``,
``wrong`` ...), taken from the enums' MAVLink names.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from pymavlink.dialects.v20 import common as _mavlink

__all__ = ["UNIT_NAMES", "TYPE_NAMES", "SIMULATED", "INSTANCES", "simulated", "FailureSpec",
           "parse_failure", "GYRO", "ACCEL", "MAG", "BARO", "GPS", "BATTERY", "MOTOR", "SENSORS",
           "OK", "OFF", "STUCK", "GARBAGE", "WRONG", "SLOW", "DELAYED", "INTERMITTENT"]


def _names(enum: str, prefixes: tuple[str, ...]) -> dict[int, str]:
    """``{value: short name}`` of a common.xml enum, the prefixes cut, in lower case."""
    names = {}
    for value, entry in _mavlink.enums[enum].items():
        if not entry.name.endswith("_ENUM_END"):
            name = entry.name
            for prefix in prefixes:
                name = name.removeprefix(prefix)
            names[value] = name.lower()
    return names


UNIT_NAMES = _names("FAILURE_UNIT", ("FAILURE_UNIT_SENSOR_", "FAILURE_UNIT_SYSTEM_"))
"""Every FAILURE_UNIT: ``{0: "gyro", ..., 101: "motor", 105: "mavlink_signal"}``."""
TYPE_NAMES = _names("FAILURE_TYPE", ("FAILURE_TYPE_",))
"""Every FAILURE_TYPE: ``{0: "ok", 1: "off", ..., 7: "intermittent"}``."""

GYRO = _mavlink.FAILURE_UNIT_SENSOR_GYRO
ACCEL = _mavlink.FAILURE_UNIT_SENSOR_ACCEL
MAG = _mavlink.FAILURE_UNIT_SENSOR_MAG
BARO = _mavlink.FAILURE_UNIT_SENSOR_BARO
GPS = _mavlink.FAILURE_UNIT_SENSOR_GPS
BATTERY = _mavlink.FAILURE_UNIT_SYSTEM_BATTERY
MOTOR = _mavlink.FAILURE_UNIT_SYSTEM_MOTOR
SENSORS = (GYRO, ACCEL, MAG, BARO, GPS)

OK = _mavlink.FAILURE_TYPE_OK
OFF = _mavlink.FAILURE_TYPE_OFF
STUCK = _mavlink.FAILURE_TYPE_STUCK
GARBAGE = _mavlink.FAILURE_TYPE_GARBAGE
WRONG = _mavlink.FAILURE_TYPE_WRONG
SLOW = _mavlink.FAILURE_TYPE_SLOW
DELAYED = _mavlink.FAILURE_TYPE_DELAYED
INTERMITTENT = _mavlink.FAILURE_TYPE_INTERMITTENT

SIMULATED: dict[int, frozenset[int]] = {
    **{unit: frozenset(TYPE_NAMES) for unit in SENSORS},
    BATTERY: frozenset((OK, OFF, WRONG)),
    MOTOR: frozenset((OK, OFF, WRONG)),
}
"""FAILURE_UNIT -> the FAILURE_TYPEs the simulator models (OK restores). What each one
does is in docs/hil-link.md, *Failures*. SYSTEM_RC_SIGNAL and SYSTEM_MAVLINK_SIGNAL are
the autopilot's own (its links), not the simulator's."""

INSTANCES: dict[int, int] = {**{unit: 1 for unit in SENSORS}, BATTERY: 1, MOTOR: 4}
"""FAILURE_UNIT -> how many instances the simulated vehicle has (instance 1..n; 0 = all).
Motors 1..4 in the rotor order of the paper: 1 front, 2 right, 3 back, 4 left."""


def simulated(unit: int, failure_type: int, instance: int = 0) -> bool:
    """True if the simulator models this failure (the autopilot answers UNSUPPORTED otherwise)."""
    return failure_type in SIMULATED.get(unit, ()) and 0 <= instance <= INSTANCES[unit]


class FailureSpec(NamedTuple):
    """One failure of the command line: FAILURE_UNIT, instance (0 = all), FAILURE_TYPE,
    and the simulation time it takes effect (0: from the start)."""

    unit: int
    instance: int
    failure_type: int
    time_s: float = 0.0

    def __str__(self) -> str:
        return (f"{UNIT_NAMES[self.unit]}:{self.instance}:{TYPE_NAMES[self.failure_type]}"
                f"@{self.time_s:g}")


def _lookup(text: str, names: dict[int, str], what: str) -> int:
    by_name = {name: value for value, name in names.items()}
    key = text.strip().lower()
    if key in by_name:
        return by_name[key]
    if key.isdigit() and int(key) in names:
        return int(key)
    raise ValueError(f"unknown failure {what} {text!r} (one of {', '.join(names.values())})")


def parse_failure(text: str) -> FailureSpec:
    """The :class:`FailureSpec` of ``UNIT:INSTANCE:TYPE[@TIME_S]`` (names or numbers, e.g.
    ``motor:1:off@30``, ``gps:0:off@12.5``, ``battery:0:wrong``), checked against
    :data:`SIMULATED`; ValueError with a one-line reason otherwise."""
    spec, at, when = text.partition("@")
    parts = spec.split(":")
    if len(parts) != 3 or (at and not when.strip()):
        raise ValueError(f"expected UNIT:INSTANCE:TYPE[@TIME_S] (e.g. motor:1:off@30), got {text!r}")
    unit = _lookup(parts[0], UNIT_NAMES, "unit")
    failure_type = _lookup(parts[2], TYPE_NAMES, "type")
    unit_name = UNIT_NAMES[unit]
    if unit not in SIMULATED:
        raise ValueError(f"{text!r}: the simulator does not model {unit_name} failures (it models "
                         f"{', '.join(UNIT_NAMES[u] for u in SIMULATED)})")
    if failure_type not in SIMULATED[unit]:
        raise ValueError(f"{text!r}: the simulator does not model {unit_name} "
                         f"{TYPE_NAMES[failure_type]} (it models "
                         f"{', '.join(TYPE_NAMES[t] for t in sorted(SIMULATED[unit]))})")
    count = INSTANCES[unit]
    try:
        instance = int(parts[1])
    except ValueError:
        instance = -1
    if not 0 <= instance <= count:
        raise ValueError(f"{text!r}: {unit_name} instance must be 0 (all) to {count}, got "
                         f"{parts[1].strip()!r}")
    try:
        time_s = float(when) if when else 0.0
    except ValueError:
        time_s = math.nan
    if not (math.isfinite(time_s) and time_s >= 0.0):
        raise ValueError(f"{text!r}: the time must be a number of seconds >= 0, got {when.strip()!r}")
    return FailureSpec(unit, instance, failure_type, time_s)
