"""The speed the paper's rate limiter runs at, from the navigator's speeds (PX4's names).

The rate limiter moves the setpoint along the straight line to the target at a speed
(a norm limit: the direction of flight is kept). Without a navigator speed (offboard
positions, the verification flights) that speed is the paper's v_max, SP_V_MAX. In the
auto modes the navigator's speeds set it instead, each step: the horizontal speed asked
for (MPC_XY_CRUISE, or DO_CHANGE_SPEED / a mission speed item), never above MPC_XY_VEL_MAX,
and the vertical speed at most MPC_Z_VEL_MAX_UP climbing and MPC_Z_VEL_MAX_DN descending.
:func:`limiter_speed_m_s` is the speed along the line at which the larger of the two
parts reaches its limit: a level leg at 5 m/s is flown at 5 m/s, a vertical one at the
vertical limit, a diagonal one at whichever binds first. The takeoff climb
(MPC_TKO_SPEED) and the landing descent (MPC_LAND_SPEED, the landing profile) are ramps
of the raw setpoint at those speeds, below the vertical limits, so the limiter follows
them unchanged. docs/control-law.md and docs/vehicle.md state the relation.
"""

from __future__ import annotations

import math

from .config import NavigatorConfig


def limiter_speed_m_s(delta_ned_m, xy_m_s: float, up_m_s: float, down_m_s: float) -> float:
    """The speed along ``delta_ned_m`` (target minus the limiter's point, NED) whose
    horizontal part is at most ``xy_m_s`` and vertical part at most ``up_m_s`` (climbing,
    delta down < 0) or ``down_m_s`` (descending); ``xy_m_s`` when there is no line."""
    dn, de, dd = (float(v) for v in delta_ned_m)
    horizontal = math.hypot(dn, de)
    length = math.hypot(horizontal, dd)
    if not length > 0.0:
        return xy_m_s
    speed = math.inf
    if horizontal > 0.0:
        speed = xy_m_s * length / horizontal
    if dd != 0.0:
        speed = min(speed, (up_m_s if dd < 0.0 else down_m_s) * length / abs(dd))
    return speed


def navigator_speed_m_s(config: NavigatorConfig, xy_m_s: float | None, delta_ned_m) -> float | None:
    """The rate limiter's speed this step for the navigator's horizontal speed ``xy_m_s``
    (None: no navigator speed applies, the limiter runs at SP_V_MAX): capped at
    MPC_XY_VEL_MAX, with the vertical limits of ``config``."""
    if xy_m_s is None:
        return None
    return limiter_speed_m_s(delta_ned_m, min(xy_m_s, config.xy_vel_max_m_s), config.z_vel_max_up_m_s,
                             config.descent_speed_m_s)
