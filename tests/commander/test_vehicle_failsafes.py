"""Every failsafe flown to its end by the whole vehicle against the real simulator, in one
process on simulation time: the mode PX4 would choose, when, and landed and disarmed where
that is the action. (The same through the MAVLink node and real clients: tests/clients.)"""

import numpy as np
import pytest

from autopilot.commander import Action, Failure, Verdict
from autopilot.navigator.mission_items import FRAME_LOCAL_NED, NAV_WAYPOINT, MissionItem
from autopilot.navigator.modes import FlightMode, px4_custom_mode

from .sim_vehicle import GPS_AND_BARO_OFF, GPS_OFF, SimVehicle

HOLD, RETURN, LAND, DESCEND = FlightMode.HOLD, FlightMode.RETURN, FlightMode.LAND, FlightMode.DESCEND


def landed_and_disarmed(s: SimVehicle) -> bool:
    return not s.vehicle.armed and s.landed


def test_gcs_loss_lands_after_com_dl_loss_t_and_com_fail_act_t_and_disarms():
    s = SimVehicle(NAV_DLL_ACT=3)
    s.gcs_every_s = 1.0
    s.take_off()
    s.run(2.0)
    last = s.vehicle.commander.datalink.last_heartbeat_s
    s.gcs_every_s = None
    assert s.run(40.0, until=lambda s: s.vehicle.mode is LAND)
    assert s.t_s - last == pytest.approx(10.0 + 5.0, abs=0.1)         # COM_DL_LOSS_T + COM_FAIL_ACT_T
    assert s.vehicle.user_mode is HOLD and s.vehicle.intended_custom_mode == px4_custom_mode(HOLD)
    assert s.run(40.0, until=landed_and_disarmed)
    assert np.hypot(*s.position[:2]) < 0.5
    assert "GCS connection loss: switching to land in 5 seconds" in s.texts


def test_a_failsafe_hold_during_a_reposition_holds_where_the_vehicle_is():
    """The user's Hold flies to a reposition target; the GCS-loss Hold (NAV_DLL_ACT 1) stops
    there and then, and keeps holding after the link is back (the reposition is over)."""
    s = SimVehicle(NAV_DLL_ACT=1, COM_DL_LOSS_T=5)
    s.gcs_every_s = 1.0
    s.take_off()
    assert s.vehicle.reposition(200.0, 0.0, -3.0, None) is None
    s.gcs_every_s = None
    assert s.run(20.0, until=lambda s: s.vehicle.commander.action is Action.HOLD)
    stopped_at = s.position[0]
    s.run(10.0)
    assert s.vehicle.mode is HOLD and abs(s.position[0] - stopped_at) < 8.0     # braking only
    s.gcs_every_s = 1.0
    s.run(10.0)
    assert abs(s.position[0] - stopped_at) < 8.0 and s.position[0] < 100.0


def test_gps_loss_descends_without_horizontal_position_and_disarms_on_the_ground():
    s = SimVehicle()
    s.take_off(4.0)
    s.hidden = GPS_OFF
    start = s.t_s
    assert s.run(5.0, until=lambda s: s.vehicle.mode is DESCEND)
    assert s.t_s - start == pytest.approx(1.0, abs=0.05)               # COM_POS_FS_DELAY
    assert s.vehicle.custom_mode == px4_custom_mode(LAND)              # PX4 reports Descend as AUTO.LAND
    assert not s.vehicle.valid.horizontal_position
    assert s.run(30.0, until=landed_and_disarmed)
    assert np.hypot(*s.position[:2]) < 1.0                             # level: no horizontal force
    assert s.t_s - start > 4.0 / 1.0                                   # not faster than MPC_Z_VEL_MAX_DN


def test_gps_and_baro_loss_descend_with_a_constant_acceleration():
    s = SimVehicle()
    s.take_off(3.0)
    s.hidden = GPS_AND_BARO_OFF
    assert s.run(5.0, until=lambda s: s.vehicle.mode is DESCEND)
    assert s.run(20.0, until=lambda s: s.landed)
    assert s.vehicle.armed                                             # no altitude: no land detection


def test_a_drained_battery_returns_the_mission_home_at_critical():
    s = SimVehicle(COM_LOW_BAT_ACT=3, COM_FAIL_ACT_T=0.0)
    items = [MissionItem(0, FRAME_LOCAL_NED, NAV_WAYPOINT, 0, 0, 0, 0, 0, 0, -5.0),
             MissionItem(1, FRAME_LOCAL_NED, NAV_WAYPOINT, 0, 0, 0, 0, 30.0, 0, -5.0),
             MissionItem(2, FRAME_LOCAL_NED, NAV_WAYPOINT, 0, 0, 0, 0, 30.0, 30.0, -5.0)]
    assert s.vehicle.set_mission(items) is None
    s.battery = lambda t: max(0.06, 0.5 - t / 30.0)     # critical (7 %) at ~13 s, floor 6 % (SIM_BAT_MIN_PCT)
    s.step()
    assert s.vehicle.start_mission() is None and s.vehicle.arm() is None
    assert s.run(30.0, until=lambda s: s.vehicle.mode is RETURN)
    assert s.vehicle.user_mode is FlightMode.MISSION and s.vehicle.commander.cause.name == "BATTERY_CRITICAL"
    assert s.t_s == pytest.approx(30.0 * (0.5 - 0.07), abs=0.2)
    assert "Critical battery level: switching to RTL" in s.texts
    assert s.run(120.0, until=landed_and_disarmed)
    assert np.hypot(*s.position[:2]) < 0.5, s.position                 # at home
    s.step()
    assert s.vehicle.mode is FlightMode.MISSION                          # disarmed: the user's mode again


def test_offboard_loss_without_manual_control_returns_home_and_lands():
    from autopilot.navigator.offboard import OffboardSetpoint
    s = SimVehicle()
    s.take_off()
    sp = OffboardSetpoint(position_ned_m=(5.0, 0.0, -3.0))
    for _ in range(int(3.0 * 50)):
        s.vehicle.offboard_setpoint(sp)
        if s.vehicle.mode is not FlightMode.OFFBOARD:
            assert s.vehicle.set_mode(FlightMode.OFFBOARD) is None
        s.step()
    lost = s.t_s
    assert s.run(3.0, until=lambda s: s.vehicle.mode is RETURN)
    assert s.t_s - lost == pytest.approx(1.0, abs=0.1)                 # COM_OF_LOSS_T, no Hold first
    assert s.vehicle.user_mode is FlightMode.OFFBOARD
    assert s.run(60.0, until=landed_and_disarmed)


def test_the_stability_failsafe_lands_when_a_loop_stays_violated():
    s = SimVehicle(SEC_FS_ACT=3, SEC_FS_T=1.0, COM_FAIL_ACT_T=0.0)
    s.take_off()
    est = s.vehicle.monitor.loops[3]
    start = None
    for _ in range(200):
        est.yx_w, est.xx_w = -10.0 * est.xx_w - 1.0, max(est.xx_w, 1.0)    # a_w < 0: k_zeta violates
        s.step()
        start = start if start is not None or not s.vehicle.commander.sector.violated_loops else s.t_s
        if s.vehicle.mode is LAND:
            break
    assert s.vehicle.mode is LAND and s.vehicle.commander.cause.name == "SECTOR_STABILITY"
    assert s.t_s - start == pytest.approx(1.0, abs=0.05)
    assert s.run(30.0, until=landed_and_disarmed)


def test_termination_stops_the_motors():
    s = SimVehicle(NAV_DLL_ACT=5)
    s.gcs_every_s = 1.0
    s.take_off()
    s.gcs_every_s = None
    assert s.run(12.0, until=lambda s: s.vehicle.mode is FlightMode.TERMINATION)
    s.run(0.1)
    assert s.vehicle.armed and s.vehicle.output is not None
    assert s.run(5.0, until=lambda s: s.landed)
    assert s.run(10.0, until=lambda s: not s.vehicle.armed)            # the land detector disarms
    assert s.vehicle.set_mode(HOLD) is not None and s.vehicle.arm() is not None
    assert s.vehicle.mode is FlightMode.TERMINATION                     # until the simulator restarts


def test_failure_injection_is_gated_checked_remembered_and_queued_for_the_simulator():
    s = SimVehicle()
    s.step()
    motor_off = Failure(101, 1, 1)
    assert s.vehicle.inject_failure(motor_off) is Verdict.DENIED       # SYS_FAILURE_EN 0
    s.vehicle.params.set("SYS_FAILURE_EN", 1)
    s.vehicle.on_param_change("SYS_FAILURE_EN", 1)
    s.vehicle.take_world_messages()
    assert s.vehicle.inject_failure(Failure(8, 1, 0)) is Verdict.UNSUPPORTED     # airspeed
    assert s.vehicle.inject_failure(motor_off) is Verdict.ACCEPTED
    assert s.vehicle.inject_failure(Failure(105, 1, 0)) is Verdict.ACCEPTED      # the autopilot's own
    assert s.vehicle.take_world_messages() == [motor_off]
    assert s.vehicle.mavlink_signal_lost
    assert [f.label for f in s.vehicle.commander.failures.all()] == ["motor 1 off", "mavlink_signal off"]
    s.vehicle.inject_failure(Failure(105, 0, 0))
    assert not s.vehicle.mavlink_signal_lost


def test_sim_parameters_are_queued_at_change_and_all_of_them_on_request():
    s = SimVehicle()
    s.vehicle.push_sim_params()
    assert dict(s.vehicle.take_world_messages()) == {"SIM_BAT_ENABLE": 1, "SIM_BAT_DRAIN": 60.0,
                                                     "SIM_BAT_MIN_PCT": 50.0, "SIM_GPS_USED": 10}
    s.vehicle.params.set("SIM_BAT_MIN_PCT", 5.0)
    s.vehicle.on_param_change("SIM_BAT_MIN_PCT", 5.0)
    assert s.vehicle.take_world_messages() == [("SIM_BAT_MIN_PCT", 5.0)]


def test_arming_is_refused_on_a_critical_battery_and_while_the_position_is_invalid():
    s = SimVehicle()
    s.battery = lambda t: 0.06
    s.run(0.5)
    assert s.vehicle.arm() == "Preflight Fail: Low battery" and not s.vehicle.armed
    assert not s.vehicle.prearm_ok
    s.battery = lambda t: 0.8
    s.hidden = GPS_OFF
    s.run(1.5)
    assert s.vehicle.arm() == "Preflight Fail: No valid local position estimate"
    assert s.vehicle.arm(force=True) is None


def test_a_mode_change_takes_over_during_the_com_fail_act_t_hold():
    s = SimVehicle(NAV_DLL_ACT=2)
    s.gcs_every_s = 1.0
    s.take_off()
    s.gcs_every_s = None
    assert s.run(15.0, until=lambda s: s.vehicle.commander.failsafe.delayed_action is Action.RTL)
    assert s.vehicle.mode is HOLD
    assert s.vehicle.set_mode(HOLD) is None                # the user's own Hold: a takeover
    s.run(10.0)
    assert s.vehicle.mode is HOLD and s.vehicle.commander.failsafe.user_takeover_active
    assert s.first_time(RETURN) is None and s.vehicle.armed
    assert s.vehicle.return_to_launch() is None           # and the user may still choose Return
    s.step()
    assert s.vehicle.mode is RETURN


def test_after_a_landing_the_users_mode_falls_back_so_that_rearming_does_not_take_off():
    """PX4's UserModeIntention::onDisarm: Land, Return, Descend and Takeoff are not kept."""
    s = SimVehicle()
    s.take_off()
    assert s.vehicle.land() is None
    assert s.run(30.0, until=landed_and_disarmed)
    s.step()
    assert s.vehicle.user_mode is HOLD and s.vehicle.mode is HOLD
    s.max_height_m = 0.0
    assert s.vehicle.arm() is None
    s.run(2.0)
    assert s.max_height_m < 0.5 and s.vehicle.armed      # armed on the ground: no climb to MIS_TAKEOFF_ALT
