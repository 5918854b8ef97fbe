"""Sticks: MANUAL_CONTROL in PX4's ranges, and what the manual modes make of them.

MANUAL_CONTROL carries x (forward, pitch), y (right, roll), z (thrust) and r
(yaw, clockwise positive) as int16. PX4's MAVLink receiver maps them to its
``manual_control_setpoint`` in [-1, 1]: pitch = x / 1000, roll = y / 1000,
yaw = r / 1000 and throttle = 2 z / 1000 - 1, i.e. z in 0..1000 with the
centre 500 (what QGroundControl's joystick and virtual joystick send for PX4,
and MAVSDK's ``set_manual_control_input(x, y, z, r)`` with z in 0..1 times
1000). :func:`sticks_from_manual_control` does the same, clipped to range, an
axis at INT16_MAX ("invalid", common.xml) taken as centred.

The modes, with PX4's parameters (``ManualConfig``):

* Position: pitch/roll stick -> horizontal velocity in the body's heading
  frame up to MPC_VEL_MANUAL (the stick vector's length capped at 1), throttle
  -> climb rate up to MPC_Z_VEL_MAX_UP / descent rate up to MPC_Z_VEL_MAX_DN,
  yaw stick -> yaw rate up to MPC_MAN_Y_MAX; after MPC_HOLD_DZ's deadzone and
  the expo curves (MPC_XY_MAN_EXPO, MPC_Z_MAN_EXPO, MPC_YAW_EXPO), as PX4's
  ``Sticks`` class. The velocity is the rate of the position setpoint
  (``PositionRateSetpoint``): centred sticks hold position.
* Altitude: throttle -> climb rate as in Position; roll/pitch stick -> roll and
  pitch angles, the tilt vector's length at most MPC_MAN_TILT_MAX (PX4's
  stick-to-attitude map, small-angle); yaw rate as in Position.
* Stabilized: tilt and yaw rate as in Altitude; throttle -> collective thrust,
  -1 -> MPC_MANTHR_MIN, 0 -> MPC_THR_HOVER, 1 -> full (PX4's MPC_THR_CURVE 0,
  whose hover-thrust estimate is here the MPC_THR_HOVER parameter).

Pure: times are simulation seconds passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

INT16_MAX = 32767
THROTTLE_ABOVE_CENTER = 0.2     # PX4 Commander: _is_throttle_above_center = throttle > 0.2
THROTTLE_LOW = -0.8             # PX4 Commander: _is_throttle_low = throttle < -0.8


class Sticks(NamedTuple):
    """PX4's manual_control_setpoint: each in [-1, 1]. Pitch forward, roll right, throttle
    up and yaw clockwise are positive (throttle -1 is the stick at the bottom)."""

    pitch: float
    roll: float
    throttle: float
    yaw: float


CENTRED = Sticks(0.0, 0.0, 0.0, 0.0)


def _axis(value: int, scale: float, offset: float, neutral: float) -> float:
    if value == INT16_MAX:
        return neutral
    v = value / scale + offset
    return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)


def sticks_from_manual_control(x: int, y: int, z: int, r: int) -> Sticks:
    """MANUAL_CONTROL's x, y, z, r as PX4 reads them (z in 0..1000, centre 500)."""
    return Sticks(pitch=_axis(x, 1000.0, 0.0, 0.0), roll=_axis(y, 1000.0, 0.0, 0.0),
                  throttle=_axis(z, 500.0, -1.0, 0.0), yaw=_axis(r, 1000.0, 0.0, 0.0))


def deadzone(value: float, dz: float) -> float:
    """PX4's math::deadzone: 0 within +-dz, rescaled to reach +-1 at +-1."""
    if abs(value) <= dz:
        return 0.0
    return (value - math.copysign(dz, value)) / (1.0 - dz)


def expo(value: float, e: float) -> float:
    """PX4's math::expo: (1 - e) x + e x^3 on x clamped to [-1, 1]."""
    x = -1.0 if value < -1.0 else (1.0 if value > 1.0 else value)
    return (1.0 - e) * x + e * x * x * x


def expo_deadzone(value: float, e: float, dz: float) -> float:
    return expo(deadzone(value, dz), e)


@dataclass(frozen=True, slots=True)
class ManualConfig:
    """The manual modes' constants; field names are the targets of PX4's parameters
    (autopilot/params/definitions.py), ``collective_max_N`` is the airframe's 4 Tmax."""

    vel_manual_m_s: float = 10.0            # MPC_VEL_MANUAL
    z_vel_max_up_m_s: float = 3.0           # MPC_Z_VEL_MAX_UP
    descent_speed_m_s: float = 1.5           # MPC_Z_VEL_MAX_DN
    man_y_max_deg_s: float = 150.0          # MPC_MAN_Y_MAX
    man_tilt_max_deg: float = 35.0          # MPC_MAN_TILT_MAX
    hold_dz: float = 0.1                    # MPC_HOLD_DZ
    xy_man_expo: float = 0.6                # MPC_XY_MAN_EXPO
    z_man_expo: float = 0.6                 # MPC_Z_MAN_EXPO
    yaw_expo: float = 0.6                   # MPC_YAW_EXPO
    thr_hover: float = 0.5                  # MPC_THR_HOVER (default: the airframe's m g / 4 Tmax)
    manthr_min: float = 0.08                # MPC_MANTHR_MIN
    rc_loss_t_s: float = 0.5                # COM_RC_LOSS_T: older sticks are lost
    rc_in_mode: int = 1                     # COM_RC_IN_MODE: 0 and 4 ignore MANUAL_CONTROL
    collective_max_N: float = math.inf      # 4 Tmax, the thrust of a full throttle stick


RC_IN_MODES_WITH_MAVLINK = frozenset({1, 2, 3})
"""COM_RC_IN_MODE values under which MANUAL_CONTROL is stick input (0: an RC transmitter
only, which the simulated vehicle has not; 4: stick input disabled)."""


def yaw_rate_rad_s(s: Sticks, c: ManualConfig) -> float:
    """Yaw stick -> yaw rate (PX4's StickYaw input), clockwise positive."""
    return expo_deadzone(s.yaw, c.yaw_expo, c.hold_dz) * math.radians(c.man_y_max_deg_s)


def climb_rate_down_m_s(s: Sticks, c: ManualConfig) -> float:
    """Throttle stick -> the vertical velocity demand (down positive), as PX4's
    FlightTaskManualAltitude: up to MPC_Z_VEL_MAX_UP up, MPC_Z_VEL_MAX_DN down."""
    up = expo_deadzone(s.throttle, c.z_man_expo, c.hold_dz)
    return -up * (c.z_vel_max_up_m_s if up > 0.0 else c.descent_speed_m_s)


def position_rate_ned_m_s(s: Sticks, psi_rad: float, c: ManualConfig) -> tuple[float, float, float]:
    """Position mode: the position setpoint's velocity (NED) from the sticks and the heading."""
    forward = expo_deadzone(s.pitch, c.xy_man_expo, c.hold_dz)
    right = expo_deadzone(s.roll, c.xy_man_expo, c.hold_dz)
    length = math.hypot(forward, right)
    if length > 1.0:                                   # PX4: the stick vector at most unit length
        forward, right = forward / length, right / length
    cp, sp = math.cos(psi_rad), math.sin(psi_rad)
    v = c.vel_manual_m_s
    return ((cp * forward - sp * right) * v, (sp * forward + cp * right) * v, climb_rate_down_m_s(s, c))


def tilt_rad(s: Sticks, c: ManualConfig) -> tuple[float, float]:
    """Altitude and Stabilized: (phi_s, theta_s) from the roll and pitch sticks, the tilt
    vector's length at most MPC_MAN_TILT_MAX (stick forward: nose down, theta < 0)."""
    tilt_max = math.radians(c.man_tilt_max_deg)
    phi, theta = s.roll * tilt_max, -s.pitch * tilt_max
    norm = math.hypot(phi, theta)
    if norm > tilt_max:
        phi, theta = phi * tilt_max / norm, theta * tilt_max / norm
    return phi, theta


def collective_thrust_N(s: Sticks, c: ManualConfig) -> float:
    """Stabilized: throttle -1, 0, 1 -> MPC_MANTHR_MIN, MPC_THR_HOVER, 1 (of 4 Tmax), linear
    in between (PX4's interpolateNXY)."""
    t = s.throttle
    if t < 0.0:
        fraction = c.manthr_min + (t + 1.0) * (c.thr_hover - c.manthr_min)
    else:
        fraction = c.thr_hover + t * (1.0 - c.thr_hover)
    return fraction * c.collective_max_N


def arming_refusal(mode_climb_rate: bool, s: Sticks) -> str | None:
    """PX4's throttle checks at arming in a manual mode (Commander::arm): in a climb-rate
    mode (Position, Altitude) the throttle must not be above centre, in Stabilized low."""
    if mode_climb_rate and s.throttle > THROTTLE_ABOVE_CENTER:
        return "Arming denied: throttle above center"
    if not mode_climb_rate and not s.throttle < THROTTLE_LOW:
        return "Arming denied: high throttle"
    return None


class ManualInput:
    """The latest sticks and when they arrived (simulation time)."""

    def __init__(self):
        self.sticks = CENTRED
        self.received_s: float | None = None

    def receive(self, t_s: float, sticks: Sticks) -> None:
        self.sticks, self.received_s = sticks, t_s

    def age_s(self, t_s: float) -> float | None:
        """Seconds since the last sticks (None: none yet)."""
        return None if self.received_s is None else max(0.0, t_s - self.received_s)

    def fresh(self, t_s: float, timeout_s: float) -> bool:
        """Sticks arrived within ``timeout_s`` of ``t_s``."""
        age = self.age_s(t_s)
        return age is not None and age <= timeout_s
