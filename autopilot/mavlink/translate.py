"""Pure translations between MAVLink messages and the core's value objects.

No sockets, no clock: every function maps numbers to numbers, so each is
unit-tested on its own. Conventions: quaternions are [w, x, y, z] (body FRD
with respect to NED), Euler angles 3-2-1, positions NED from the local origin
(the home position), flat-earth conversion for geodetic coordinates.
"""

from __future__ import annotations

import math

import numpy as np

from mavkit.geo import geodetic_to_ned, ned_to_geodetic  # noqa: F401 (ned_to_geodetic re-exported)

from ..core import SectorReport, VehicleState

def quaternion_to_euler(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """[w, x, y, z] -> (roll, pitch, yaw), 3-2-1."""
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def euler_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def _finite(values) -> bool:
    return all(math.isfinite(v) for v in values)


def state_from_odometry(msg) -> VehicleState | None:
    """ODOMETRY (frame LOCAL_NED, velocity NED) -> VehicleState; None if not usable."""
    q = msg.q
    values = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz, *q,
              msg.rollspeed, msg.pitchspeed, msg.yawspeed)
    if not _finite(values) or abs(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2 - 1.0) > 1e-3:
        return None
    return VehicleState(
        zeta_ned_m=np.array([msg.x, msg.y, msg.z]),
        v_I_ned_m_s=np.array([msg.vx, msg.vy, msg.vz]),
        eta_rad=np.array(quaternion_to_euler(*q)),
        w_frd_rad_s=np.array([msg.rollspeed, msg.pitchspeed, msg.yawspeed]),
    )


def state_from_hil_state_quaternion(msg, home: tuple[float, float, float]) -> VehicleState | None:
    """HIL_STATE_QUATERNION (degE7, mm, cm/s) -> VehicleState; None if not usable."""
    q = msg.attitude_quaternion
    values = (*q, msg.rollspeed, msg.pitchspeed, msg.yawspeed)
    if not _finite(values) or abs(sum(c * c for c in q) - 1.0) > 1e-3:
        return None
    north, east, down = geodetic_to_ned(msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3, home)
    return VehicleState(
        zeta_ned_m=np.array([north, east, down]),
        v_I_ned_m_s=np.array([msg.vx, msg.vy, msg.vz]) * 0.01,
        eta_rad=np.array(quaternion_to_euler(*q)),
        w_frd_rad_s=np.array([msg.rollspeed, msg.pitchspeed, msg.yawspeed]),
    )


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
