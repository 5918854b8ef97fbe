"""Speeds that mean what they say: the navigator's speeds drive the paper's rate limiter.

Unit checks of the relation (:mod:`autopilot.navigator.speed`), then the flown speed of a
long level leg, navigator -> FlightController -> Simulator in one process, for both
airframes: MPC_XY_CRUISE and DO_CHANGE_SPEED above SP_V_MAX (3 m/s) are flown at the asked
speed. The second-order setpoint filter only delays the ramp (its DC gain is 1), so the
speed over the middle of the leg is the asked one; STARMAC's paper gains leave its
velocity loop underdamped, so it oscillates about the asked speed (measured: peak 6.9 m/s
at 5 m/s asked) and the check is on the mean.
"""

import math

import numpy as np
import pytest

from autopilot.navigator import FlightMode, NavigatorConfig
from autopilot.navigator.speed import limiter_speed_m_s, navigator_speed_m_s

from .closed_loop import SimFlight

LEG_M = 100.0
WINDOW_M = (30.0, 80.0)       # the middle of the leg, where the vehicle cruises
SPEED_TOL_M_S = 0.25          # 5 % of 5 m/s


def test_level_vertical_and_diagonal_lines():
    assert limiter_speed_m_s((10.0, 0.0, 0.0), 5.0, 3.0, 1.5) == pytest.approx(5.0)
    assert limiter_speed_m_s((0.0, 0.0, -10.0), 5.0, 3.0, 1.5) == pytest.approx(3.0)     # climb
    assert limiter_speed_m_s((0.0, 0.0, 10.0), 5.0, 3.0, 1.5) == pytest.approx(1.5)      # descent
    # 45 degrees up: the vertical part binds (3 m/s of climb, so 3 m/s horizontal too)
    assert limiter_speed_m_s((6.0, 8.0, -10.0), 5.0, 3.0, 1.5) == pytest.approx(3.0 * math.sqrt(2))
    # shallow descent: the horizontal part binds
    speed = limiter_speed_m_s((30.0, 40.0, 5.0), 5.0, 3.0, 1.5)
    assert speed * 50.0 / math.hypot(50.0, 5.0) == pytest.approx(5.0)
    assert limiter_speed_m_s((0.0, 0.0, 0.0), 5.0, 3.0, 1.5) == 5.0


def test_mpc_xy_vel_max_caps_the_asked_speed_and_offboard_keeps_sp_v_max():
    config = NavigatorConfig(xy_vel_max_m_s=7.0)
    assert navigator_speed_m_s(config, 12.0, (1.0, 0.0, 0.0)) == pytest.approx(7.0)
    assert navigator_speed_m_s(config, 4.0, (1.0, 0.0, 0.0)) == pytest.approx(4.0)
    assert navigator_speed_m_s(config, None, (1.0, 0.0, 0.0)) is None


def cruise(airframe: str, config: NavigatorConfig, change_speed_m_s: float | None = None) -> np.ndarray:
    """Take off to 5 m, fly a level 100 m leg north (DO_REPOSITION, at the cruise speed or a
    DO_CHANGE_SPEED); (north, vn) of each step while flying it."""
    f = SimFlight(airframe, config)
    f.run(0.5)
    f.arm()
    assert f.nav.takeoff(5.0) is None
    assert f.run(20.0, until=lambda f: f.nav.mode is FlightMode.HOLD)
    f.run(5.0)
    if change_speed_m_s is not None:
        assert f.nav.set_speed(change_speed_m_s) is None
    assert f.nav.reposition(LEG_M, 0.0, -5.0) is None
    samples = []
    for _ in range(int(40.0 / f.Ts_s)):
        f.step()
        s = f.state()
        samples.append((float(s.zeta_ned_m[0]), float(s.v_I_ned_m_s[0])))
    return np.array(samples)


def mid_leg_speed(samples: np.ndarray) -> float:
    inside = samples[(samples[:, 0] > WINDOW_M[0]) & (samples[:, 0] < WINDOW_M[1])]
    return float(inside[:, 1].mean())


@pytest.mark.parametrize("airframe", ["starmac", "hummingbird"])
def test_mpc_xy_cruise_above_sp_v_max_is_flown(airframe):
    samples = cruise(airframe, NavigatorConfig(cruise_speed_m_s=5.0))
    assert mid_leg_speed(samples) == pytest.approx(5.0, abs=SPEED_TOL_M_S)
    assert samples[-1, 0] == pytest.approx(LEG_M, abs=0.5)          # and it stops there


@pytest.mark.parametrize("airframe", ["starmac", "hummingbird"])
def test_do_change_speed_is_flown_and_capped_at_mpc_xy_vel_max(airframe):
    samples = cruise(airframe, NavigatorConfig(), change_speed_m_s=8.0)
    assert mid_leg_speed(samples) == pytest.approx(8.0, abs=0.4)
    capped = cruise(airframe, NavigatorConfig(xy_vel_max_m_s=4.0), change_speed_m_s=8.0)
    assert mid_leg_speed(capped) == pytest.approx(4.0, abs=0.2)
