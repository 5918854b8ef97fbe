"""The vehicle's logic between the MAVLink adapter and the control law (no sockets)."""

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import Status, VehicleState
from autopilot.flights import load_flight
from autopilot.params import ParamStore
from autopilot.vehicle import SEVERITY_WARNING, Vehicle


def state(z=0.0):
    return VehicleState(np.array([0.0, 0.0, z]), np.zeros(3), np.zeros(3), np.zeros(3))


@pytest.fixture
def vehicle():
    return Vehicle(ParamStore(load_airframe("starmac")))


def test_disarmed_vehicle_commands_nothing_and_refuses_to_arm_without_sensors(vehicle):
    assert vehicle.arm() is not None and not vehicle.armed
    assert vehicle.on_sensors(0, state()) is None
    assert vehicle.arm() is None and vehicle.armed


def test_duplicate_sample_gets_the_cached_answer_without_a_new_step(vehicle):
    vehicle.on_sensors(0, state())
    vehicle.arm()
    assert vehicle.takeoff(2.0) is None
    first = vehicle.on_sensors(20000, state())
    samples = vehicle.monitor.loops[0].samples
    again = vehicle.on_sensors(20000, state(z=-5.0))
    assert again is first and vehicle.monitor.loops[0].samples == samples


def test_time_going_backwards_disarms(vehicle):
    vehicle.on_sensors(0, state())
    vehicle.arm()
    vehicle.on_sensors(20000, state())
    assert vehicle.on_sensors(0, state()) is None
    assert not vehicle.armed
    assert any(e.severity == SEVERITY_WARNING and "restarted" in e.text for e in vehicle.take_events())
    # the new navigator has the parameters' manual-mode constants (4 Tmax for attitude thrust)
    assert vehicle.navigator.manual_config.collective_max_N == 4 * vehicle.config.Tmax_N


def test_sensors_lost_is_reported_once_and_blocks_arming(vehicle):
    vehicle.on_sensors(0, state())
    vehicle.sensors_lost()
    vehicle.sensors_lost()
    assert [e.text for e in vehicle.take_events()].count("Simulator link lost: sensors unhealthy") == 1
    assert vehicle.arm() is not None


def test_scripted_flight_starts_armed_at_hover_thrust():
    v = Vehicle(ParamStore(load_airframe("starmac")), load_flight("paper"))
    thrust = v.on_sensors(0, state(z=-1.0))
    assert v.armed
    np.testing.assert_allclose(thrust, v.config.hover_thrust_N / 4, rtol=1e-9)


def test_violation_and_recovery_are_announced(vehicle):
    vehicle.on_sensors(0, state())
    vehicle.arm()
    vehicle.on_sensors(20_000, state())      # a step closes the loops (Hold: all four)
    vehicle.sector_reports()
    est = vehicle.monitor.loops[3]
    est.yx, est.xx = -10.0, 1.0            # a = -10: k_zeta = 1.5 > 0.1 violates
    assert vehicle.sector_reports()[3].status is Status.VIOLATED
    est.yx = 1.0
    vehicle.sector_reports()
    texts = [e.text for e in vehicle.take_events()]
    assert any("position (k_zeta) violated" in t for t in texts)
    assert any("position (k_zeta) recovered" in t for t in texts)


def test_a_margin_hovering_about_1_is_announced_once(vehicle):
    vehicle.on_sensors(0, state())
    vehicle.arm()
    vehicle.on_sensors(20_000, state())
    vehicle.sector_reports()
    est = vehicle.monitor.loops[3]
    k = vehicle.controller.gains[3]
    for margin in (1.02, 0.99, 1.01, 0.98, 1.03, 0.97, 0.5):     # -k a about 1, then well below
        est.yx, est.xx = -margin / k, 1.0
        vehicle.sector_reports()
    texts = [e.text for e in vehicle.take_events() if "position (k_zeta)" in e.text]
    assert len(texts) == 2 and "violated" in texts[0] and "recovered" in texts[1]


def test_a_gain_the_measured_sector_coefficient_forbids_is_refused(vehicle):
    est = vehicle.monitor.loops[3]
    est.yx, est.xx = -0.6, 1.0             # a = -0.6: k_zeta must stay below 1.67
    assert vehicle.gain_guard("POS_K_ZETA", 1.5) is None
    reason = vehicle.gain_guard("POS_K_ZETA", 2.0)
    assert "Corollary 1" in reason and "SEC_GAIN_GUARD" in reason
    assert vehicle.gain_guard("SP_V_MAX", 99.0) is None       # not a gain


def test_a_parameter_change_is_in_force_at_once_and_flown_from_the_next_step(vehicle):
    vehicle.on_sensors(0, state())
    vehicle.arm()
    vehicle.params.set("ATT_K_YW", 20.0)
    vehicle.on_param_change("ATT_K_YW", 20.0)
    assert vehicle.controller.config.k_yw == vehicle.config.k_yw == 20.0
    spinning = VehicleState(np.array([0.0, 0.0, -1.0]), np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 1.0]))
    out = vehicle.on_sensors(20000, spinning) is not None and vehicle.output
    y_w_z = vehicle.config.I_b_kg_m2[2] * 1.0
    assert out.Gamma_c_frd_Nm[2] == pytest.approx(20.0 * (out.signals.x_eta[2] - y_w_z))


def test_control_then_finish_step_is_on_sensors_split_at_the_answer():
    """The node answers between the two halves; the monitor still sees every step once,
    and a repeated time does not change it."""
    whole, split = (Vehicle(ParamStore(load_airframe("starmac")), load_flight("paper")) for _ in range(2))
    for k in range(200):
        s = state(z=-1.0 - 0.001 * k)
        thrust = whole.on_sensors(k * 20000, s)
        np.testing.assert_array_equal(split.control(k * 20000, s), thrust)
        split.finish_step()
        split.control(k * 20000, s)                 # a re-sent sample: cached, no new step
        split.finish_step()
    sums = lambda v: [(e.samples, e.yx, e.xx) for e in v.monitor.loops.values()]  # noqa: E731
    assert sums(split) == sums(whole) and all(e.samples == 200 for e in split.monitor.loops.values())


def at(north_m, down_m=-5.0):
    return VehicleState(np.array([north_m, 0.0, down_m]), np.zeros(3), np.zeros(3), np.zeros(3))


def test_geofence_breach_follows_the_parameters_and_is_announced_once_per_transition(vehicle):
    assert vehicle.geofence_breach() is None                        # no sample yet
    vehicle.params.set("GF_MAX_HOR_DIST", 50.0)
    vehicle.on_param_change("GF_MAX_HOR_DIST", 50.0)
    for k, north in enumerate((10.0, 49.0, 51.0, 60.0, 40.0)):
        vehicle.on_sensors(k * 20000, at(north))
    texts = [e.text for e in vehicle.take_events() if "Geofence" in e.text]
    assert texts == ["Geofence breached: 51.0 m from home, GF_MAX_HOR_DIST is 50 m",
                     "Geofence: inside again"]
    vehicle.on_sensors(100000, at(70.0))
    assert vehicle.geofence_breach() == "70.0 m from home, GF_MAX_HOR_DIST is 50 m"
    vehicle.params.set("GF_ACTION", 0)
    vehicle.on_param_change("GF_ACTION", 0)
    assert vehicle.geofence_breach() is None                        # PX4: no check at all


def test_fence_and_rally_points_survive_a_simulator_restart(vehicle):
    from tests.geofence.test_geofence import box
    from tests.navigator.test_rtl import rally
    vehicle.on_sensors(0, state())
    assert vehicle.set_fence(box(-50, -50, 50, 50)) is None
    assert vehicle.set_rally_points([rally(40, 0)]) is None
    vehicle.on_sensors(20000, state())
    vehicle.on_sensors(0, state())                                   # time went backwards
    assert len(vehicle.geofence.items) == 4 and len(vehicle.navigator.rally_points) == 1
    vehicle.on_sensors(20000, at(60.0))
    assert vehicle.geofence_breach() == "outside the inclusion polygon (items 0-3)"


def test_arming_again_right_after_an_auto_disarm_is_a_new_arming(vehicle):
    """Found by the soak: a client that armed right after the automatic disarm (before the
    next sample) was disarmed again at once, the navigator never having seen the disarm."""
    t = 0
    vehicle.on_sensors(t, state())
    assert vehicle.arm() is None
    while vehicle.armed and t < 30_000_000:        # on the ground: COM_DISARM_PRFLT disarms
        t += 20_000
        vehicle.on_sensors(t, state())
    assert not vehicle.armed and t == pytest.approx(10_000_000, abs=40_000)
    assert vehicle.arm() is None                   # at once, before the next sample
    armed_at = t
    while vehicle.armed and t < armed_at + 30_000_000:
        t += 20_000
        vehicle.on_sensors(t, state())
    assert t - armed_at == pytest.approx(10_000_000, abs=40_000)   # a whole new COM_DISARM_PRFLT


def test_a_reset_clears_every_component_from_one_place_and_keeps_the_parameters_and_the_clock(vehicle):
    from autopilot.commander import Failure
    from autopilot.commander.failures import TYPE_OFF, UNIT_RC_SIGNAL
    from mavkit.reset import ResetPose
    from tests.geofence.test_geofence import box
    from tests.navigator.test_rtl import rally
    vehicle.on_sensors(0, state())
    vehicle.params.set("SYS_FAILURE_EN", 1)
    vehicle.on_param_change("SYS_FAILURE_EN", 1)
    assert vehicle.set_fence(box(-50, -50, 50, 50)) is None
    assert vehicle.set_rally_points([rally(40, 0)]) is None
    assert vehicle.set_home((47.0, 8.0, 500.0)) is None
    assert vehicle.arm() is None and vehicle.takeoff(2.0) is None
    for k in range(1, 50):
        vehicle.on_sensors(k * 20_000, state(z=-0.02 * k))
    vehicle.inject_failure(Failure(UNIT_RC_SIGNAL, TYPE_OFF, 0))    # the autopilot's own failure
    assert vehicle.monitor.loops[0].samples > 0
    assert vehicle.commander.failures.active(UNIT_RC_SIGNAL) == TYPE_OFF
    pose = ResetPose(5.0, -3.0, 0.0, 1.0)
    assert vehicle.request_reset(pose) == "Reset denied: armed (disarm first)"
    vehicle.disarm(force=True)
    vehicle.take_world_messages()
    assert vehicle.request_reset(pose) is None and vehicle.request_reset(pose) is None
    assert vehicle.take_world_messages() == [pose]                  # once, for the simulator
    assert vehicle.arm() == "Arming denied: reset in progress"
    assert vehicle.reset() == []
    assert vehicle.reset_pending is None and not vehicle.armed
    assert all(e.samples == 0 and e.xx == 0.0 for e in vehicle.monitor.loops.values())
    assert vehicle.mission_items == [] and vehicle.navigator.mission.total == 0
    assert vehicle.geofence.items == [] and vehicle.navigator.rally_points == []
    np.testing.assert_array_equal(vehicle.navigator.home.ned_m, [0.0, 0.0, 0.0])
    assert vehicle.commander.failures.active(UNIT_RC_SIGNAL) == 0 and not vehicle.in_failsafe
    np.testing.assert_allclose(vehicle.controller.conditioner.rate_limiter.value, [5.0, -3.0, 0.0])
    assert vehicle.params.get("SYS_FAILURE_EN") == 1                # parameters stay
    assert vehicle.events[-1].text == "Reset: at rest at north 5 m, east -3 m, yaw 57.2958 deg"
    at_pose = VehicleState(np.array([5.0, -3.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3))
    vehicle.on_sensors(50 * 20_000, at_pose)                        # the clock goes on
    assert vehicle.time_us == 1_000_000 and vehicle.arm() is None
    # the parameters back to their start values too, put in force; SIM_* ones for the simulator
    vehicle.disarm()
    vehicle.params.set("SIM_BAT_DRAIN", 10.0)
    vehicle.on_param_change("SIM_BAT_DRAIN", 10.0)
    vehicle.take_world_messages()
    assert vehicle.request_reset(pose, restore_params=True) is None
    assert sorted(vehicle.reset()) == ["SIM_BAT_DRAIN", "SYS_FAILURE_EN"]
    assert vehicle.params.get("SYS_FAILURE_EN") == 0 and not vehicle.commander.config.failure_injection
    assert ("SIM_BAT_DRAIN", 60.0) in vehicle.take_world_messages()
    assert vehicle.events[-1].text.endswith(", 2 parameters restored")
