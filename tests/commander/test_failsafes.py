"""PX4's failsafe framework, condition by condition, on a clock stepped by hand.

Each test is a PX4 rule (commander/failsafe/framework.cpp, failsafe.cpp) with this vehicle's
parameters: what acts, after how long, how it ends, and who may take over.
"""

import pytest

from autopilot.commander import Action, Cause, Failure
from autopilot.commander.failures import TYPE_OFF, TYPE_OK, UNIT_RC_SIGNAL
from autopilot.navigator.modes import FlightMode
from autopilot.state_source import Validity

from .stepper import Stepper, battery

HOLD, RETURN, LAND, MISSION = FlightMode.HOLD, FlightMode.RETURN, FlightMode.LAND, FlightMode.MISSION
GPS_OFF = Validity(attitude=True, horizontal_velocity=False, horizontal_position=False, vertical=True)


def flying(**config) -> Stepper:
    s = Stepper(**config)
    s.gcs_every_s = 1.0
    s.arm()
    s.run(1.0)
    return s


# -- GCS connection loss (NAV_DLL_ACT, COM_DL_LOSS_T, COM_FAIL_ACT_T) -----------------------------

def test_gcs_loss_holds_com_fail_act_t_then_returns_and_the_return_outlives_the_link():
    s = flying(dll_act=2)                              # Return; COM_DL_LOSS_T 10, COM_FAIL_ACT_T 5
    s.run(20.0)
    last_heartbeat = max(t for t in [s.t_s - 1.0] if t >= 0)
    s.gcs_every_s = None                               # the ground station goes quiet
    assert s.run(20.0, until=lambda s: s.mode is HOLD and s.c.failsafe.delayed_action is Action.RTL)
    assert s.c.datalink.lost and s.t_s - last_heartbeat == pytest.approx(10.0, abs=1.05)
    held_at = s.t_s
    assert "GCS connection loss: switching to RTL in 5 seconds" in s.texts()
    assert "Connection to ground station lost" in s.texts()
    assert s.run(10.0, until=lambda s: s.mode is RETURN)
    assert s.t_s - held_at == pytest.approx(5.0, abs=0.05)
    assert s.c.action is Action.RTL and s.c.cause is Cause.GCS_CONNECTION_LOSS
    s.gcs_every_s = 1.0                                # the link is back: RTL stays (mode change clears)
    s.run(3.0)
    assert "GCS connection regained" in s.texts() and s.mode is RETURN
    s.set_mode(HOLD)
    s.step()
    assert s.mode is HOLD and s.c.action is Action.NONE


def test_gcs_loss_counts_only_after_a_heartbeat_was_seen():
    s = Stepper(dll_act=3)
    s.arm()
    s.run(60.0)
    assert s.mode is HOLD and s.c.action is Action.NONE and not s.notices


def test_gcs_loss_is_ignored_disarmed_and_when_landing():
    s = Stepper(dll_act=2)
    s.gcs_every_s = 1.0
    s.run(2.0)
    s.gcs_every_s = None
    s.run(15.0)
    assert s.c.datalink.lost and s.c.action is Action.NONE        # disarmed
    land = flying(dll_act=2)
    land.set_mode(LAND)
    land.gcs_every_s = None
    land.run(20.0)
    assert land.mode is LAND and land.c.action is Action.NONE


def test_com_fail_act_t_zero_acts_at_once():
    s = flying(dll_act=3, fail_act_t_s=0.0)
    s.gcs_every_s = None
    assert s.run(12.0, until=lambda s: s.mode is LAND)
    assert HOLD not in [m for t, m in s.modes if t > 1.5]


@pytest.mark.parametrize("act, action", [(5, Action.TERMINATE), (6, Action.DISARM)])
def test_gcs_loss_terminate_and_disarm_act_at_once_and_allow_no_takeover(act, action):
    s = flying(dll_act=act)
    s.gcs_every_s = None
    assert s.run(12.0, until=lambda s: s.c.action is action)
    assert not s.c.takeover_allowed()
    if action is Action.TERMINATE:
        assert s.mode is FlightMode.TERMINATION
        s.armed = False
        s.gcs_every_s = 1.0
        s.run(2.0)
        assert s.c.terminated and s.c.prearm_failure(HOLD)    # never clears (until a restart)


# -- user takeover -------------------------------------------------------------------------

def test_a_mode_change_during_the_hold_takes_over_and_lasts_while_the_condition_does():
    s = flying(dll_act=2, low_bat_act=3)
    s.gcs_every_s = None
    s.run(12.0)
    assert s.mode is HOLD and s.c.failsafe.delayed_action is Action.RTL
    assert s.c.takeover_allowed()
    s.set_mode(MISSION)
    s.mission = True
    s.run(20.0)
    assert s.mode is MISSION and s.c.failsafe.user_takeover_active and s.c.action is Action.WARN
    s.battery = battery(0.06)                          # a new condition (Hold or worse) ends the takeover
    s.run(1.0)
    assert not s.c.failsafe.user_takeover_active and s.c.in_failsafe


def test_geofence_hold_allows_takeover_by_mode_switch_only_and_clears_on_mode_change():
    s = flying(gf_action=2)
    s.geofence = "maximum distance to home exceeded"
    s.run(0.1)
    assert s.mode is HOLD and s.c.action is Action.HOLD and s.c.cause is Cause.GEOFENCE_BREACH
    assert any("Geofence" in t for t in s.texts())
    s.geofence = None
    s.run(2.0)
    assert s.c.action is Action.HOLD                   # outlives the breach ...
    s.set_mode(RETURN)
    s.step()
    assert s.mode is RETURN and s.c.action is Action.NONE   # ... until the mode changes


def test_already_returning_a_return_failsafe_is_only_a_warning():
    s = flying(dll_act=2)
    s.set_mode(RETURN)
    s.gcs_every_s = None
    s.run(20.0)
    assert s.mode is RETURN and s.c.action is Action.WARN and HOLD not in [m for _, m in s.modes[1:]]


# -- battery (BAT_*_THR, COM_LOW_BAT_ACT) ------------------------------------------------------

def test_battery_low_warns_critical_returns_emergency_lands():
    s = flying(low_bat_act=3)
    s.battery = battery(0.5)
    s.run(1.0)
    s.battery = battery(0.10)
    s.run(1.0)
    assert s.mode is HOLD and s.c.action is Action.WARN
    assert ("Low battery level, return advised") in s.texts()
    s.battery = battery(0.06)
    assert s.run(10.0, until=lambda s: s.mode is RETURN)
    assert "Critical battery level: switching to RTL in 5 seconds" in s.texts()
    s.battery = battery(0.04)
    s.run(0.2)
    assert s.mode is LAND and s.c.cause is Cause.BATTERY_EMERGENCY    # no second Hold
    s.battery = battery(0.5)                           # the warning only rises while armed
    s.run(2.0)
    assert s.mode is LAND and s.c.battery.warning == 3


def test_battery_warning_no_worse_than_at_arming_only_warns():
    s = Stepper(low_bat_act=2)
    s.battery = battery(0.06)
    s.run(1.0)
    assert s.c.prearm_failure(HOLD) == "Preflight Fail: Low battery"
    s.arm()                                            # forced past the check, as a user may
    s.run(10.0)
    assert s.mode is HOLD and s.c.action is Action.WARN
    s.battery = battery(0.04)
    assert s.run(10.0, until=lambda s: s.mode is LAND)


def test_battery_reports_stopping_make_it_unhealthy_and_in_flight_count_as_a_disconnect():
    s = Stepper(low_bat_act=2)
    s.battery = battery(0.8)
    s.run(1.0)
    s.arm()                                            # connected at arming
    s.run(1.0)
    s.battery = None                                   # BATTERY OFF in the simulator
    assert s.run(6.0, until=lambda s: s.c.battery.unhealthy)
    assert "Battery unhealthy" in s.texts() and "Battery 1 disconnected" in s.texts()
    assert s.c.battery.warning == 2                    # critical: COM_LOW_BAT_ACT Land
    assert s.run(6.0, until=lambda s: s.mode is LAND)
    assert s.c.prearm_failure(HOLD) == "Preflight Fail: Battery unhealthy"


def test_battery_unhealthy_just_after_arming_disarms():
    s = Stepper()
    s.battery = battery(0.8)
    s.run(1.0)
    s.battery = None
    s.run(5.5)
    assert s.c.battery.unhealthy
    s.arm()
    s.run(0.1)
    assert s.c.action is Action.DISARM


# -- position loss (COM_POS_FS_DELAY) and the fallback chain -----------------------------------------

def test_position_invalid_longer_than_com_pos_fs_delay_descends():
    s = flying(pos_fs_delay_s=1.0)
    s.valid = GPS_OFF
    lost = s.t_s
    assert s.run(3.0, until=lambda s: s.mode is FlightMode.DESCEND)
    assert s.t_s - lost == pytest.approx(1.0, abs=0.05)
    assert "Failsafe activated: Autopilot disengaged, switching to descend" in s.texts()
    assert s.c.prearm_failure(HOLD) == "Preflight Fail: No valid local position estimate"
    s.valid = Validity()
    s.run(0.2)
    assert s.mode is HOLD and s.c.action is Action.NONE        # the mode fallback clears with it


def test_without_attitude_the_vehicle_terminates():
    s = flying()
    s.valid = Validity(attitude=False)
    s.step()
    assert s.mode is FlightMode.TERMINATION


def test_a_failsafe_return_without_position_falls_back_to_descend_not_land():
    s = flying(dll_act=2, fail_act_t_s=0.0)
    s.gcs_every_s = None
    s.run(11.0)
    assert s.mode is RETURN
    s.valid = GPS_OFF
    s.run(1.1)
    assert s.mode is FlightMode.DESCEND


# -- offboard loss (COM_OF_LOSS_T, COM_OBL_RC_ACT) ---------------------------------------------

def test_offboard_loss_without_manual_control_returns_as_px4_does():
    s = flying()                                       # COM_OBL_RC_ACT 0 (Position), NAV_RCL_ACT 2
    s.offboard_fresh = True
    s.set_mode(FlightMode.OFFBOARD)
    s.run(1.0)
    s.offboard_fresh = False
    s.step()
    assert s.mode is RETURN and s.user_mode is FlightMode.OFFBOARD    # no COM_FAIL_ACT_T wait
    s.offboard_fresh = True                            # setpoints again: back to Offboard
    s.step()
    assert s.mode is FlightMode.OFFBOARD


@pytest.mark.parametrize("obl, rc_in_mode, mode", [(5, 1, HOLD), (4, 1, LAND), (0, 4, FlightMode.POSITION),
                                                   (1, 4, FlightMode.ALTITUDE), (2, 4, FlightMode.STABILIZED)])
def test_offboard_loss_actions(obl, rc_in_mode, mode):
    s = flying(obl_rc_act=obl, rc_in_mode=rc_in_mode)
    s.offboard_fresh = True
    s.set_mode(FlightMode.OFFBOARD)
    s.run(1.0)
    s.offboard_fresh = False
    s.run(0.1)
    assert s.mode is mode


def test_position_mode_without_position_falls_back_to_altitude_then_stabilized():
    s = flying()
    s.sticks = True
    s.set_mode(FlightMode.POSITION)
    s.run(1.0)
    assert s.mode is FlightMode.POSITION
    s.valid = GPS_OFF
    assert s.run(1.2, until=lambda s: s.mode is FlightMode.ALTITUDE)       # COM_POS_FS_DELAY, no wait
    assert s.c.action is Action.FALLBACK_ALTCTRL and s.user_mode is FlightMode.POSITION
    s.valid = Validity(horizontal_velocity=False, horizontal_position=False, vertical=False)
    assert s.run(1.2, until=lambda s: s.mode is FlightMode.STABILIZED)
    s.sticks = False                                   # the sticks go too: NAV_RCL_ACT (Return), which
    assert s.run(7.0, until=lambda s: s.mode is FlightMode.DESCEND)     # cannot run: Land, then Descend
    s.valid = Validity()
    s.sticks = True
    s.run(0.2)
    assert s.mode is RETURN                            # the RC-loss Return, possible again, lasts
    s.set_mode(FlightMode.POSITION)                    # until a mode change
    s.step()
    assert s.mode is FlightMode.POSITION


# -- manual control loss (COM_RC_LOSS_T, NAV_RCL_ACT) ------------------------------------------------

def test_manual_control_loss_needs_it_seen_and_then_acts_with_nav_rcl_act():
    s = flying(rcl_act=3)                              # lost at arming: ignored
    s.run(5.0)
    assert s.c.action is Action.NONE
    s.manual_control_s = s.t_s
    s.run(0.2, until=None)
    for _ in range(5):
        s.manual_control_s = s.t_s
        s.step()
    assert s.run(7.0, until=lambda s: s.mode is LAND)   # 0.5 s after the last input, + 5 s Hold
    assert "Manual control lost" in s.texts()


def test_an_injected_rc_signal_off_is_manual_control_loss():
    s = flying(rcl_act=3, fail_act_t_s=0.0)
    s.sticks = True
    s.run(1.0)
    s.c.failures.apply(Failure(UNIT_RC_SIGNAL, TYPE_OFF, 0))      # the sticks still arrive
    assert s.run(0.1, until=lambda s: s.mode is LAND)
    assert "Manual control lost" in s.texts()
    s.c.failures.apply(Failure(UNIT_RC_SIGNAL, TYPE_OK, 0))
    s.set_mode(HOLD)
    s.step()
    assert s.mode is HOLD


# -- the stability failsafe (SEC_FS_ACT, SEC_FS_T) ---------------------------------------------

class Estimate:
    def __init__(self, yx_w, xx_w, eps_min=1e-4):
        self.yx_w, self.xx_w, self.eps_min = yx_w, xx_w, eps_min


@pytest.mark.parametrize("act, mode, action", [(1, HOLD, Action.WARN), (2, HOLD, Action.HOLD),
                                               (3, LAND, Action.LAND)])
def test_a_loop_violated_on_its_windowed_coefficient_for_sec_fs_t_acts(act, mode, action):
    s = flying(sec_fs_act=act, sec_fs_t_s=2.0, fail_act_t_s=0.0)
    ok = Estimate(1.0, 1.0)
    s.c.sector.estimates = [ok, ok, ok, Estimate(-10.0, 1.0)]  # a_w = -10: k 1.5 -> margin 15
    s.c.sector.gains = [1.0, 1.0, 1.0, 1.5]
    start = s.t_s
    assert s.run(3.0, until=lambda s: s.c.action is action)
    assert s.t_s - start == pytest.approx(2.0, abs=0.05) and s.mode is mode
    assert s.c.conditions & 2048


def test_a_violation_shorter_than_sec_fs_t_does_nothing():
    s = flying(sec_fs_act=3, sec_fs_t_s=2.0)
    good, bad = Estimate(1.0, 1.0), Estimate(-10.0, 1.0)
    s.c.sector.gains = [1.0] * 4
    for _ in range(5):
        s.c.sector.estimates = [good, good, good, bad]
        s.run(1.5)
        s.c.sector.estimates = [good] * 4
        s.run(0.5)
    assert s.c.action is Action.NONE


# -- arming checks ---------------------------------------------------------------------------

def test_arming_is_refused_while_a_condition_holds_with_px4s_words():
    s = Stepper(dll_act=1)
    s.gcs_every_s = 1.0
    s.run(2.0)
    assert s.c.prearm_failure(HOLD) is None
    s.gcs_every_s = None
    s.run(12.0)
    assert s.c.prearm_failure(HOLD) == "Preflight Fail: No connection to the ground control station"
    s = Stepper(gf_action=3)
    s.geofence = "outside"
    s.run(0.1)
    assert s.c.prearm_failure(HOLD) == "Preflight Fail: Vehicle outside geofence"
