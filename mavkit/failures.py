"""The failures the simulator models: (FAILURE_UNIT, FAILURE_TYPE) pairs of MAV_CMD_INJECT_FAILURE.

Shared by both ends of the HIL link (docs/hil-link.md): the autopilot answers a ground
station's MAV_CMD_INJECT_FAILURE (420) at once from this table (UNSUPPORTED for a pair not
in it) and forwards the accepted ones to the simulator, which applies them.

This is the minimal version the commander work needs (the simulator work owns the table
and replaces it); the API is fixed: ``SUPPORTED`` and ``is_supported``. FAILURE_TYPE_OK
(0) restores a unit and is supported for every unit that has a failure.

The autopilot itself handles FAILURE_UNIT_SYSTEM_RC_SIGNAL (104) and
FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL (105); they are not in this table.
"""

from __future__ import annotations

# FAILURE_UNIT (common.xml)
SENSOR_GYRO, SENSOR_ACCEL, SENSOR_MAG, SENSOR_BARO, SENSOR_GPS = 0, 1, 2, 3, 4
SYSTEM_BATTERY, SYSTEM_MOTOR = 100, 101
# FAILURE_TYPE (common.xml)
OK, OFF, STUCK, GARBAGE, WRONG = 0, 1, 2, 3, 4

_SENSOR_TYPES = (OK, OFF, STUCK, GARBAGE, WRONG)

SUPPORTED: frozenset[tuple[int, int]] = frozenset(
    [(unit, kind) for unit in (SENSOR_GYRO, SENSOR_ACCEL, SENSOR_MAG, SENSOR_BARO, SENSOR_GPS)
     for kind in _SENSOR_TYPES]
    + [(SYSTEM_MOTOR, kind) for kind in (OK, OFF, WRONG)]
    + [(SYSTEM_BATTERY, kind) for kind in (OK, OFF, WRONG)])
"""Every (FAILURE_UNIT, FAILURE_TYPE) the simulator applies."""


def is_supported(unit: int, kind: int) -> bool:
    """True if the simulator models failure ``kind`` (FAILURE_TYPE) of ``unit`` (FAILURE_UNIT)."""
    return (unit, kind) in SUPPORTED
