"""Pure translations between MAVLink messages and the core's value objects.

No sockets, no clock: every function maps numbers to numbers, so each is
unit-tested on its own. Conventions: quaternions are [w, x, y, z] (body FRD
with respect to NED), Euler angles 3-2-1, positions NED from the local origin
(the home position), flat-earth conversion for geodetic coordinates. The state
messages of the simulator become the vehicle state in ``autopilot.state_source``.
"""

from __future__ import annotations

import math

import numpy as np

from mavkit.geo import geodetic_to_ned, ned_to_geodetic  # noqa: F401 (ned_to_geodetic re-exported)

from ..commander import BatteryReading
from ..core import SectorReport
from ..state_source import quaternion_to_euler  # noqa: F401 (re-exported)

def euler_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def actuator_controls(thrust_cmd_N: np.ndarray | None, Tmax_N: float) -> list[float]:
    """Rotor thrust commands -> HIL_ACTUATOR_CONTROLS.controls (16 values, motors in [0, 1])."""
    controls = [0.0] * 16
    if thrust_cmd_N is not None:
        for i in range(4):
            controls[i] = min(max(float(thrust_cmd_N[i]) / Tmax_N, 0.0), 1.0)
    return controls


def _nan(value: float | None) -> float:
    return math.nan if value is None else float(value)


def sector_status_fields(report: SectorReport) -> dict[str, float | int]:
    """SectorReport -> the fields of SECTOR_STABILITY_STATUS (NaN where unknown)."""
    return {"loop": int(report.loop), "k": float(report.k), "a": _nan(report.a),
            "bound": _nan(report.bound), "margin": _nan(report.margin),
            "input_energy": float(report.input_energy), "a_windowed": _nan(report.a_windowed),
            "status": int(report.status)}


MIRROR_SUFFIX = ("YW", "ETA", "VI", "ZETA")
"""NAMED_VALUE_FLOAT names are SEC_A_<loop>, SEC_M_<loop>, SEC_S_<loop> (docs/mavlink-dialect.md)."""


def sector_mirror(report: SectorReport) -> list[tuple[str, float]]:
    """The stock-dialect mirror of one loop: (name, value) pairs for NAMED_VALUE_FLOAT."""
    suffix = MIRROR_SUFFIX[int(report.loop)]
    return [(f"SEC_A_{suffix}", _nan(report.a)), (f"SEC_M_{suffix}", _nan(report.margin)),
            (f"SEC_S_{suffix}", float(int(report.status)))]


def battery_reading(msg) -> BatteryReading:
    """The simulator's BATTERY_STATUS -> :class:`BatteryReading` (MAVLink's unknowns -> None):
    voltages[0] the pack in mV, current cA, consumed mAh, remaining %."""
    mv, ca, mah, pct = msg.voltages[0], msg.current_battery, msg.current_consumed, msg.battery_remaining
    return BatteryReading(voltage_V=None if mv == 65535 else mv * 1e-3,
                          current_A=None if ca == -1 else ca * 1e-2,
                          consumed_mAh=None if mah == -1 else float(mah),
                          remaining=None if pct == -1 else pct * 1e-2)
