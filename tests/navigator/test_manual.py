"""Sticks: the MANUAL_CONTROL mapping, and the manual modes flown in one process.

The mapping tests pin PX4's conventions (z 0..1000 centre 500; MAVSDK's z 0..1 times
1000). The flights run the real :class:`~autopilot.vehicle.Vehicle` against the real
simulator, sticks fed as QGroundControl's virtual joystick sends them (25 Hz), time
stepped by hand: deterministic.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import Loop, Status
from autopilot.navigator import FlightMode
from autopilot.navigator import manual as m
from autopilot.params import ParamStore
from autopilot.vehicle import Vehicle
from sim import Simulator
from verification.run import vehicle_state

CONFIG = m.ManualConfig(collective_max_N=40.0, thr_hover=0.45)


# ----------------------------------------------------------------------------- the mapping

@pytest.mark.parametrize("z, throttle", [(0, -1.0), (250, -0.5), (500, 0.0), (1000, 1.0),
                                         (-1000, -1.0), (1500, 1.0), (m.INT16_MAX, 0.0)])
def test_throttle_is_z_in_0_to_1000_centre_500(z, throttle):
    assert m.sticks_from_manual_control(0, 0, z, 0).throttle == throttle


def test_x_y_r_are_thousandths_clipped_and_int16_max_is_centred():
    s = m.sticks_from_manual_control(1000, -500, 500, 250)
    assert s == m.Sticks(pitch=1.0, roll=-0.5, throttle=0.0, yaw=0.25)
    assert m.sticks_from_manual_control(2000, -2000, 500, m.INT16_MAX) == m.Sticks(1.0, -1.0, 0.0, 0.0)


def test_mavsdk_inputs_map_as_its_manual_control_impl_sends_them():
    # set_manual_control_input(x, y, z, r): int16(value * 1000), z in 0..1
    x, y, z, r = (int(v * 1000) for v in (0.5, -0.25, 0.5, 1.0))
    assert m.sticks_from_manual_control(x, y, z, r) == m.Sticks(0.5, -0.25, 0.0, 1.0)


def test_deadzone_and_expo_are_pxs():
    assert m.expo_deadzone(0.09, 0.6, 0.1) == 0.0
    assert m.expo_deadzone(1.0, 0.6, 0.1) == pytest.approx(1.0)
    assert m.expo_deadzone(-1.0, 0.6, 0.1) == pytest.approx(-1.0)
    half = (0.55 - 0.1) / 0.9                                  # the deadzone rescales to 0.5
    assert m.expo_deadzone(0.55, 0.6, 0.1) == pytest.approx(0.4 * half + 0.6 * half ** 3)


def test_position_mode_velocity_is_in_the_heading_frame_and_the_stick_vector_capped():
    east = m.position_rate_ned_m_s(m.Sticks(1.0, 0.0, 0.0, 0.0), math.pi / 2, CONFIG)
    np.testing.assert_allclose(east, (0.0, CONFIG.vel_manual_m_s, 0.0), atol=1e-12)
    diagonal = m.position_rate_ned_m_s(m.Sticks(1.0, 1.0, 0.0, 0.0), 0.0, CONFIG)
    assert math.hypot(diagonal[0], diagonal[1]) == pytest.approx(CONFIG.vel_manual_m_s)
    assert m.position_rate_ned_m_s(m.Sticks(0.0, 0.0, 1.0, 0.0), 0.0, CONFIG)[2] == -CONFIG.z_vel_max_up_m_s
    assert m.position_rate_ned_m_s(m.Sticks(0.0, 0.0, -1.0, 0.0), 0.0, CONFIG)[2] == CONFIG.descent_speed_m_s
    assert m.position_rate_ned_m_s(m.Sticks(0.05, -0.05, 0.05, 0.0), 0.3, CONFIG) == (0.0, 0.0, 0.0)


def test_yaw_rate_and_tilt_from_the_sticks():
    assert m.yaw_rate_rad_s(m.Sticks(0.0, 0.0, 0.0, 1.0), CONFIG) == pytest.approx(math.radians(150.0))
    phi, theta = m.tilt_rad(m.Sticks(1.0, 0.0, 0.0, 0.0), CONFIG)
    assert (phi, theta) == (0.0, pytest.approx(-math.radians(35.0)))        # forward: nose down
    phi, theta = m.tilt_rad(m.Sticks(1.0, 1.0, 0.0, 0.0), CONFIG)
    assert math.hypot(phi, theta) == pytest.approx(math.radians(35.0)) and phi == -theta


@pytest.mark.parametrize("throttle, fraction", [(-1.0, 0.08), (-0.5, 0.08 + 0.5 * 0.37), (0.0, 0.45),
                                                (0.5, 0.725), (1.0, 1.0)])
def test_stabilized_thrust_rescaled_to_the_hover_thrust(throttle, fraction):
    thrust = m.collective_thrust_N(m.Sticks(0.0, 0.0, throttle, 0.0), CONFIG)
    assert thrust == pytest.approx(fraction * CONFIG.collective_max_N)


def test_arming_throttle_checks_are_px4s():
    centred, low = m.Sticks(0.0, 0.0, 0.0, 0.0), m.Sticks(0.0, 0.0, -1.0, 0.0)
    assert m.arming_refusal(True, centred) is None
    assert m.arming_refusal(True, m.Sticks(0.0, 0.0, 0.3, 0.0)) == "Arming denied: throttle above center"
    assert m.arming_refusal(False, centred) == "Arming denied: high throttle"
    assert m.arming_refusal(False, low) is None


# ----------------------------------------------------------------------------- flights

QGC_PERIOD_S = 0.04                     # the virtual joystick's Timer: 40 ms, 25 Hz


class Flight:
    """A Vehicle against the simulator, sticks sent every 40 ms of simulation time."""

    def __init__(self, airframe: str = "starmac"):
        af = load_airframe(airframe)
        self.sim = Simulator(af, start_hovering=False)
        self.vehicle = Vehicle(ParamStore(af))
        self.Ts_us = round(af.control.Ts_s * 1e6)
        self.t_us = 0
        self.stick: tuple[int, int, int, int] | None = None     # x, y, z, r; None: nothing sent
        self._next_stick_us = 0
        self.events: list[str] = []
        self.step()

    @property
    def t_s(self) -> float:
        return self.t_us * 1e-6

    def set_param(self, name: str, value) -> None:
        self.vehicle.params.set(name, value)
        self.vehicle.on_param_change(name, value)

    def step(self, seconds: float = 0.0):
        for _ in range(max(1, round(seconds * 1e6 / self.Ts_us))):
            if self.stick is not None and self.t_us >= self._next_stick_us:
                self.vehicle.manual_control(*self.stick)
                self._next_stick_us = self.t_us + round(QGC_PERIOD_S * 1e6)
            thrust = self.vehicle.on_sensors(self.t_us, vehicle_state(self.sim.measured_signals()[0]))
            self.sim.advance([0.0] * 4 if thrust is None else thrust, self.Ts_us * 1e-6)
            self.t_us += self.Ts_us
            self.events += [e.text for e in self.vehicle.take_events()]

    def sticks(self, x=0, y=0, z=500, r=0, seconds: float = 0.0):
        self.stick = (x, y, z, r)
        self._next_stick_us = self.t_us
        self.step(seconds)

    @property
    def truth(self):
        return self.sim.truth()

    def position(self) -> np.ndarray:
        return np.asarray(self.truth.position_ned_m)

    def velocity(self) -> np.ndarray:
        return np.asarray(self.truth.velocity_ned_m_s)

    def take_off_in_position_mode(self, climb_s: float = 3.0, settle_s: float = 15.0) -> None:
        """Full throttle for ``climb_s``, then centred sticks until it has settled (the
        STARMAC's Table II position loop is underdamped: it overshoots by a quarter)."""
        self.sticks(seconds=0.1)
        assert self.vehicle.set_mode(FlightMode.POSITION) is None
        assert self.vehicle.arm() is None
        self.sticks(z=1000, seconds=climb_s)
        self.sticks(seconds=settle_s)


def test_position_mode_takes_off_moves_north_with_the_stick_and_stops_when_it_centres():
    f = Flight()
    f.take_off_in_position_mode()
    start = f.position()
    assert -start[2] > 4.0, f"climbed only to {-start[2]:.2f} m"
    f.sticks(x=1000, seconds=3.0)                              # full forward (heading north)
    assert f.velocity()[0] > 1.5
    f.sticks(seconds=25.0)                                     # centred
    stopped = f.position()
    # the rate limiter's point moved 3 s at MPC_VEL_MANUAL (10 m/s, below MPC_XY_VEL_MAX)
    assert stopped[0] - start[0] == pytest.approx(30.0, abs=0.5)
    assert abs(stopped[1] - start[1]) < 0.05 and abs(stopped[2] - start[2]) < 0.3
    assert np.linalg.norm(f.velocity()) < 0.2                 # the last swing of the overshoot
    f.sticks(seconds=10.0)
    np.testing.assert_allclose(f.position(), stopped, atol=0.3)    # and holds there
    assert f.vehicle.running_loops == frozenset(Loop)
    f.sticks(z=0, seconds=15.0)                                # throttle down: lands, disarms
    assert not f.vehicle.armed and f.truth.landed


def test_altitude_mode_climbs_with_the_throttle_and_tilts_with_the_stick():
    f = Flight()
    f.take_off_in_position_mode()
    assert f.vehicle.set_mode(FlightMode.ALTITUDE) is None
    f.sticks(z=750, seconds=6.0)                               # half up: climb
    climb = m.expo_deadzone(0.5, 0.6, 0.1) * 3.0
    assert -f.velocity()[2] == pytest.approx(climb, abs=0.1)
    f.sticks(seconds=6.0)
    assert abs(f.velocity()[2]) < 0.05                         # centred: altitude held
    f.sticks(y=500, seconds=3.0)                               # half right: 17.5 deg of roll
    assert f.truth.euler_rad[0] == pytest.approx(math.radians(17.5), abs=math.radians(1.0))
    assert f.velocity()[1] > 0.5 and abs(f.velocity()[2]) < 0.2
    reports = {r.loop: r.status for r in f.vehicle.sector_reports()}
    assert reports[Loop.POSITION] is Status.IDLE and reports[Loop.VELOCITY] is not Status.IDLE
    f.sticks(seconds=0.1)
    assert f.vehicle.set_mode(FlightMode.POSITION) is None    # back: brakes and holds


def test_stabilized_mode_holds_the_commanded_tilt():
    f = Flight()
    f.take_off_in_position_mode(climb_s=4.0)
    assert f.vehicle.set_mode(FlightMode.STABILIZED) is None
    f.sticks(x=-400, seconds=2.5)                              # back 40 %: 14 deg nose up
    assert f.truth.euler_rad[1] == pytest.approx(math.radians(14.0), abs=math.radians(1.0))
    assert abs(f.truth.euler_rad[0]) < math.radians(1.0)
    assert f.vehicle.running_loops == {Loop.ANGULAR_MOMENTUM, Loop.ATTITUDE}
    reports = {r.loop: r.status for r in f.vehicle.sector_reports()}
    assert reports[Loop.VELOCITY] is reports[Loop.POSITION] is Status.IDLE


def test_switching_to_a_manual_mode_needs_recent_sticks():
    f = Flight()
    for mode in (FlightMode.POSITION, FlightMode.ALTITUDE, FlightMode.STABILIZED):
        assert f.vehicle.set_mode(mode) == (f"Switching to {mode.value} is currently not possible: "
                                            "No manual control input")
    f.sticks(seconds=0.1)
    assert f.vehicle.set_mode(FlightMode.ALTITUDE) is None
    f.stick = None                                             # the joystick is switched off
    f.step(0.6)
    assert f.vehicle.set_mode(FlightMode.POSITION) is not None
    assert f.vehicle.arm() == "Arming denied: No manual control input"


def test_arming_in_a_manual_mode_needs_the_throttle_low():
    f = Flight()
    f.sticks(z=700, seconds=0.1)
    assert f.vehicle.set_mode(FlightMode.POSITION) is None
    assert f.vehicle.arm() == "Arming denied: throttle above center"
    assert f.vehicle.arm(force=True) is None and f.vehicle.disarm() is None
    f.sticks(z=500, seconds=0.1)
    assert f.vehicle.set_mode(FlightMode.STABILIZED) is None
    assert f.vehicle.arm() == "Arming denied: high throttle"
    f.sticks(z=0, seconds=0.1)
    assert f.vehicle.arm() is None


@pytest.mark.parametrize("action, mode", [(2, FlightMode.RETURN), (3, FlightMode.LAND), (1, FlightMode.HOLD)])
def test_stick_loss_in_flight_triggers_nav_rcl_act(action, mode):
    f = Flight()
    f.set_param("NAV_RCL_ACT", action)
    f.take_off_in_position_mode()
    f.stick = None
    f.step(0.4)
    assert f.vehicle.mode is FlightMode.POSITION               # COM_RC_LOSS_T is 0.5 s
    f.step(0.3)
    assert f.vehicle.mode is FlightMode.HOLD                   # COM_FAIL_ACT_T's Hold (5 s) first
    assert "Manual control lost" in f.events
    f.step(5.0)
    assert f.vehicle.mode is mode


def test_an_injected_rc_signal_off_ignores_the_sticks_into_the_rc_loss_failsafe():
    from autopilot.commander import Failure, Verdict
    from autopilot.commander.failures import TYPE_OFF, TYPE_OK, UNIT_RC_SIGNAL
    f = Flight()
    f.set_param("SYS_FAILURE_EN", 1)
    f.set_param("NAV_RCL_ACT", 3)
    f.set_param("COM_FAIL_ACT_T", 0.0)
    f.take_off_in_position_mode()
    assert f.vehicle.inject_failure(Failure(UNIT_RC_SIGNAL, TYPE_OFF, 0)) is Verdict.ACCEPTED
    f.sticks(x=1000, seconds=1.0)                              # still sent: ignored
    assert f.vehicle.manual_control_age(f.t_s) > 0.9
    assert f.vehicle.mode is FlightMode.LAND and "Manual control lost" in f.events
    assert np.linalg.norm(f.velocity()[:2]) < 0.5              # the push was not flown
    assert f.vehicle.take_world_messages() == []               # the autopilot's own unit
    assert f.vehicle.inject_failure(Failure(UNIT_RC_SIGNAL, TYPE_OK, 0)) is Verdict.ACCEPTED
    f.sticks(seconds=0.2)
    assert f.vehicle.set_mode(FlightMode.POSITION) is None and f.vehicle.mode is FlightMode.POSITION


def test_stale_sticks_are_flown_centred():
    f = Flight()
    f.set_param("NAV_RCL_ACT", 4)                              # (undefined in PX4: a warning only)
    f.take_off_in_position_mode()
    f.sticks(x=1000, seconds=1.0)
    f.stick = None                                             # lost while pushing forward
    f.step(20.0)
    assert f.vehicle.mode is FlightMode.POSITION and "Manual control lost" in f.events
    assert np.linalg.norm(f.velocity()) < 0.3                  # it stopped: the sticks are centred
    # the push (1 s) and the stale stick until COM_RC_LOSS_T (0.5 s), at MPC_VEL_MANUAL 10 m/s
    assert f.vehicle.output.zeta_d_ned_m[0] < 16.0


def test_stick_loss_disarms_with_nav_rcl_act_6():
    f = Flight()
    f.set_param("NAV_RCL_ACT", 6)
    f.take_off_in_position_mode()
    f.stick = None
    f.step(1.0)
    assert not f.vehicle.armed and "Disarmed by failsafe" in f.events


def test_stick_loss_is_ignored_in_the_modes_com_rcl_except_names():
    f = Flight()
    f.set_param("COM_RCL_EXCEPT", 2)                           # bit 1: Hold
    f.take_off_in_position_mode()
    assert f.vehicle.set_mode(FlightMode.HOLD) is None
    f.stick = None
    f.step(1.0)
    assert f.vehicle.mode is FlightMode.HOLD and "Manual control lost" in f.events
    f.set_param("COM_RCL_EXCEPT", 0)
    f.sticks(seconds=0.2)
    f.stick = None
    f.step(6.0)                                                # COM_RC_LOSS_T, COM_FAIL_ACT_T's Hold
    assert f.vehicle.mode is FlightMode.RETURN


def test_com_rc_in_mode_4_ignores_manual_control():
    f = Flight()
    f.set_param("COM_RC_IN_MODE", 4)
    f.sticks(seconds=0.2)
    assert f.vehicle.manual_control_s is None and f.vehicle.manual_control_age(f.t_s) is None
    assert f.vehicle.set_mode(FlightMode.POSITION) is not None
    f.set_param("COM_RC_IN_MODE", 1)
    f.sticks(seconds=0.2)
    assert f.vehicle.manual_control_age(f.t_s) <= QGC_PERIOD_S + 0.04     # sent between steps
