"""MAV_CMD_SECTORPILOT_RESET on the HIL link: the simulator puts the vehicle at rest on the
ground at the pose, failures cleared, battery full, and time goes on (docs/hil-link.md, Reset).
One process: a World stepped as ``run_lockstep`` steps it (:class:`tests.sim.world_link.WorldLink`)."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from mavkit.failures import GPS, MOTOR, OFF
from mavkit.reset import MAV_CMD_SECTORPILOT_RESET
from sim.hil_messages import FIELDS_UPDATED

from .world_link import WorldLink, by_type

DRAINING = (("SIM_BAT_DRAIN", 5.0),)        # a pack that empties in 5 s of hover
STOPPED = [0.0] * 4


def reset(link: WorldLink, north=0.0, east=0.0, down=0.0, yaw_deg=0.0) -> bytes:
    return link.inject(0, 0, params=(north, east, down, yaw_deg, 0, 0, 0), command=MAV_CMD_SECTORPILOT_RESET)


def test_reset_puts_the_vehicle_at_rest_on_the_ground_at_the_pose_with_failures_cleared_and_time_going_on():
    link = WorldLink("gps:0:off@0.1", "motor:1:off@0.2", "motor:2:off@5.0", params=DRAINING,
                     start_ned_m=(1.0, 2.0, -10.0), velocity_ned_m_s=(3.0, 0.0, -1.0))
    before = [by_type(d) for d in link.run(100)]       # 1 s: falling on three rotors, GPS off
    assert link.sim.motor_gain[0] == 0.0 and "HIL_GPS" not in before[-1]
    assert before[90]["BATTERY_STATUS"].battery_remaining < 90
    t_reset = link.time_usec
    link.step(after=reset(link, 5.0, -3.0, 0.0, 90.0), controls=STOPPED)   # a disarmed autopilot
    after = [by_type(d) for d in link.run(20, controls=STOPPED)]
    first = after[0]
    ack = first["COMMAND_ACK"]
    assert (ack.command, ack.result) == (MAV_CMD_SECTORPILOT_RESET, mavlink.MAV_RESULT_ACCEPTED)
    odometry = first["ODOMETRY"]
    assert odometry.time_usec == t_reset + link.Ts_us                  # time went on
    assert math.isclose(odometry.x, 5.0) and math.isclose(odometry.y, -3.0) and odometry.z == 0.0
    assert (odometry.vx, odometry.vy, odometry.vz) == (0.0, 0.0, 0.0)
    w, x, y, z = odometry.q
    yaw_deg = math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    assert math.isclose(yaw_deg, 90.0, abs_tol=1e-4)          # float32 on the wire
    assert first["HIL_SENSOR"].fields_updated == FIELDS_UPDATED
    assert first["BATTERY_STATUS"].battery_remaining == 100            # full, reported at once
    assert link.sim.motor_gain == (1.0,) * 4 and link.sim.landed
    assert link.sim.rotor_thrust_N == [0.0] * 4
    assert any("HIL_GPS" in d for d in after)                          # GPS failure cleared
    last = after[-1]["ODOMETRY"]                                       # at rest on the ground
    assert math.isclose(last.x, 5.0) and math.isclose(last.y, -3.0) and last.z == 0.0
    # the --fail failure still to come (motor 2 at 5 s) was dropped
    link.run(500, controls=STOPPED)
    assert link.sim.motor_gain == (1.0,) * 4
    assert link.log_lines[-1].startswith("reset at north 5 m, east -3 m")


def test_a_reset_off_the_ground_is_denied_and_changes_nothing():
    link = WorldLink(start_ned_m=(0.0, 0.0, -10.0))
    link.run(5)
    link.step(after=reset(link, down=-2.0))
    msgs = by_type(link.step())
    assert msgs["COMMAND_ACK"].result == mavlink.MAV_RESULT_DENIED
    assert msgs["ODOMETRY"].z < -9.0
    assert "down -2 m" in link.log_lines[-1]


def test_the_same_commands_at_the_same_steps_give_the_same_run_through_a_reset():
    def run():
        link = WorldLink("motor:0:off@0.05", seed=3)
        out = link.run(10)
        out.append(link.step(after=reset(link, 1.0, 1.0, 0.0, 30.0)))
        out += link.run(10)
        out.append(link.step(after=link.inject(MOTOR, OFF, 1)))
        out.append(link.step(after=link.inject(GPS, OFF)))
        return out + link.run(10)
    assert run() == run()


def test_a_reset_starts_the_sensors_drifting_errors_again_as_a_fresh_start_does():
    """After a long run the receiver's Gauss-Markov error and the drifts have grown (a shared
    test vehicle runs for thousands of seconds); a reset puts them back to zero, so the
    estimate after a reset is as close to the truth as after a start."""
    from sim.sensors import SensorParams
    link = WorldLink(sensors=SensorParams())
    link.run(3000, controls=STOPPED)                   # 30 s on the ground
    sensors = link.world.sensors
    assert any(abs(e) > 1e-3 for e in sensors.gps.position_error_ned_m)
    assert sensors.baro.drift_hPa != 0.0 and any(b != 0.0 for b in sensors.gyro._bias)
    turn_on = list(sensors.gyro._turn_on)
    link.step(after=reset(link), controls=STOPPED)
    assert sensors.gps.position_error_ned_m == (0.0, 0.0, 0.0)
    assert sensors.baro.drift_hPa == 0.0 and sensors.gyro._bias == [0.0, 0.0, 0.0]
    assert sensors.gyro._turn_on == turn_on            # the part's own bias stays
    after = [by_type(d) for d in link.run(100, controls=STOPPED)]
    assert any("HIL_GPS" in d for d in after) and all("HIL_SENSOR" in d for d in after)
