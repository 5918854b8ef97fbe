"""Offboard setpoints: their frames, their freshness, and yaw from a yaw rate.

A SET_POSITION_TARGET_LOCAL_NED (or _GLOBAL_INT, converted by the MAVLink
side) becomes an :class:`OffboardSetpoint`. Body and offset frames are
resolved into local NED on arrival, with the vehicle's yaw and position then,
as PX4's mavlink receiver does: BODY_NED and BODY_FRD rotate by the yaw only
(x forward, y right, z down), BODY_OFFSET_NED and LOCAL_OFFSET_NED add the
position to a NED offset. Yaw is always absolute (NED).

A SET_ATTITUDE_TARGET becomes one with an attitude (roll, pitch, yaw of its
quaternion) or body rates, and a normalised collective thrust (0..1 of the
airframe's 4 Tmax, PX4's normalised thrust): flown as the core's
``AttitudeSetpoint`` or ``RateSetpoint`` (docs/control-law.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import AttitudeSetpoint, PositionSetpoint, RateSetpoint, VehicleState, VelocitySetpoint

# MAV_FRAME values offboard setpoints use
FRAME_LOCAL_NED, FRAME_LOCAL_OFFSET_NED, FRAME_BODY_NED, FRAME_BODY_OFFSET_NED = 1, 7, 8, 9
FRAME_BODY_FRD = 12
OFFBOARD_FRAMES = {FRAME_LOCAL_NED, FRAME_LOCAL_OFFSET_NED, FRAME_BODY_NED, FRAME_BODY_OFFSET_NED,
                   FRAME_BODY_FRD}
_ROTATED = {FRAME_BODY_NED, FRAME_BODY_FRD}
_OFFSET = {FRAME_LOCAL_OFFSET_NED, FRAME_BODY_NED, FRAME_BODY_OFFSET_NED, FRAME_BODY_FRD}


@dataclass(frozen=True, slots=True)
class OffboardSetpoint:
    """What one offboard setpoint asks for (None: not given). Position wins over velocity
    when both are given (the controller has no velocity feed-forward); an attitude wins
    over body rates (PX4). ``thrust`` goes with an attitude or body rates."""

    position_ned_m: tuple[float, float, float] | None = None
    velocity_ned_m_s: tuple[float, float, float] | None = None
    yaw_rad: float | None = None
    yaw_rate_rad_s: float | None = None
    frame: int = FRAME_LOCAL_NED        # MAV_FRAME of position and velocity
    attitude_rad: tuple[float, float, float] | None = None         # roll, pitch, yaw (NED)
    body_rates_frd_rad_s: tuple[float, float, float] | None = None
    thrust: float = 0.0                 # normalised collective thrust, 0..1 of 4 Tmax

    @property
    def is_attitude(self) -> bool:
        """A SET_ATTITUDE_TARGET setpoint (attitude or body rates)."""
        return self.attitude_rad is not None or self.body_rates_frd_rad_s is not None


def _yaw_rotation(psi_rad: float, v) -> np.ndarray:
    c, s = math.cos(psi_rad), math.sin(psi_rad)
    x, y, z = (float(c_) for c_ in v)
    return np.array([c * x - s * y, s * x + c * y, z])


def resolve(sp: OffboardSetpoint, state: VehicleState) -> OffboardSetpoint:
    """The same setpoint in LOCAL_NED, with the vehicle's yaw and position now."""
    psi = float(state.eta_rad[2])
    position, velocity = sp.position_ned_m, sp.velocity_ned_m_s
    if position is not None:
        offset = _yaw_rotation(psi, position) if sp.frame in _ROTATED else np.array(position, float)
        base = state.zeta_ned_m if sp.frame in _OFFSET else np.zeros(3)
        position = tuple(float(x) for x in base + offset)
    if velocity is not None and sp.frame in _ROTATED:
        velocity = tuple(float(x) for x in _yaw_rotation(psi, velocity))
    return OffboardSetpoint(position, velocity, sp.yaw_rad, sp.yaw_rate_rad_s, FRAME_LOCAL_NED)


def check(sp: OffboardSetpoint) -> str | None:
    """Why this setpoint cannot be flown, or None."""
    if sp.is_attitude:
        values = [*(sp.attitude_rad or ()), *(sp.body_rates_frd_rad_s or ()), sp.thrust]
        return None if all(math.isfinite(v) for v in values) else "Offboard setpoint not finite"
    if sp.frame not in OFFBOARD_FRAMES:
        return f"Offboard frame {sp.frame} not supported"
    if sp.position_ned_m is None and sp.velocity_ned_m_s is None:
        return "Offboard setpoint without position or velocity not supported"
    values = [*(sp.position_ned_m or ()), *(sp.velocity_ned_m_s or ())]
    if not all(math.isfinite(v) for v in values):
        return "Offboard setpoint not finite"
    return None


class OffboardInput:
    """The latest resolved setpoint, when it arrived, and the integrated yaw setpoint."""

    def __init__(self):
        self.setpoint: OffboardSetpoint | None = None
        self.received_s: float | None = None
        self._last_step_s: float | None = None

    def receive(self, t_s: float, sp: OffboardSetpoint) -> None:
        self.setpoint, self.received_s = sp, t_s

    def fresh(self, t_s: float, timeout_s: float) -> bool:
        """A setpoint arrived within ``timeout_s`` of ``t_s``."""
        return self.received_s is not None and t_s - self.received_s <= timeout_s

    def control(self, t_s: float, psi_s_rad: float, collective_max_N: float):
        """The controller setpoint now; ``psi_s_rad`` is the yaw setpoint so far,
        ``collective_max_N`` the thrust of a normalised thrust of 1."""
        sp = self.setpoint
        dt = 0.0 if self._last_step_s is None else t_s - self._last_step_s
        self._last_step_s = t_s
        if sp.attitude_rad is not None:
            phi, theta, psi = sp.attitude_rad
            return AttitudeSetpoint((phi, theta, psi), sp.thrust * collective_max_N)
        if sp.body_rates_frd_rad_s is not None:
            return RateSetpoint(sp.body_rates_frd_rad_s, sp.thrust * collective_max_N)
        if sp.yaw_rad is not None and math.isfinite(sp.yaw_rad):
            psi = sp.yaw_rad
        elif sp.yaw_rate_rad_s is not None and math.isfinite(sp.yaw_rate_rad_s):
            psi = math.remainder(psi_s_rad + sp.yaw_rate_rad_s * dt, math.tau)
        else:
            psi = psi_s_rad
        if sp.position_ned_m is not None:
            return PositionSetpoint(np.array(sp.position_ned_m, dtype=float), psi)
        return VelocitySetpoint(np.array(sp.velocity_ned_m_s, dtype=float), psi)

    def restart(self) -> None:
        """Entering OFFBOARD: the yaw rate integrates from the next step on."""
        self._last_step_s = None
