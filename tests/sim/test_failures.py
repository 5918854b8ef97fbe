"""A world where things fail: sensor failures change what the simulator sends, motor failures
change the plant, MAV_CMD_INJECT_FAILURE and ``--fail`` do the same, deterministically.

Everything runs in one process through :class:`tests.sim.world_link.WorldLink` (a World
stepped as ``run_lockstep`` steps it), and every datagram is decoded with pymavlink.
Hummingbird: Ts = 10 ms, HIL_GPS every 20 steps, BATTERY_STATUS every 10.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from airframes import G_M_S2
from mavkit.failures import (ACCEL, BARO, DELAYED, GARBAGE, GPS, GYRO, INTERMITTENT, MAG, MOTOR,
                             OFF, OK, SLOW, STUCK, UNIT_NAMES, WRONG)
from mavkit.geo import EARTH_RADIUS_M
from sim.failures import FailureChannel
from sim.hil_messages import (ACCEL_UPDATED, BARO_UPDATED, FIELDS_UPDATED, GYRO_UPDATED,
                              MAG_UPDATED)
from sim.sensors import FailureEffects, GyroParams

from .world_link import WorldLink, by_type, fields, int32_bits, parse

GYRO_FIELDS, ACCEL_FIELDS = ("xgyro", "ygyro", "zgyro"), ("xacc", "yacc", "zacc")
MAG_FIELDS, BARO_FIELDS = ("xmag", "ymag", "zmag"), ("abs_pressure", "pressure_alt", "temperature")
HORIZONTAL, VERTICAL = ("x", "y", "vx", "vy"), ("z", "vz")
ATTITUDE = ("rollspeed", "pitchspeed", "yawspeed")


def nan(msg, names) -> bool:
    return all(math.isnan(getattr(msg, n)) for n in names)


def finite(msg, names) -> bool:
    return all(math.isfinite(getattr(msg, n)) for n in names)


def gps_steps(datagrams) -> list[int]:
    return [k for k, d in enumerate(datagrams) if "HIL_GPS" in by_type(d)]


# ---- sensor failures: what the simulator sends -----------------------------------------------

@pytest.mark.parametrize("unit, bits, names", [
    (GYRO, GYRO_UPDATED, GYRO_FIELDS), (ACCEL, ACCEL_UPDATED, ACCEL_FIELDS),
    (MAG, MAG_UPDATED, MAG_FIELDS), (BARO, BARO_UPDATED, BARO_FIELDS)])
def test_a_sensor_off_sends_nan_with_its_fields_updated_bits_cleared_until_ok(unit, bits, names):
    link = WorldLink(f"{UNIT_NAMES[unit]}:0:off@0.05")
    sent = [by_type(d) for d in link.run(10)]
    link.step(after=link.inject(unit, OK))
    restored = by_type(link.step())
    before, after = sent[4], sent[5]
    assert before["HIL_SENSOR"].fields_updated == FIELDS_UPDATED and finite(before["HIL_SENSOR"], names)
    assert after["HIL_SENSOR"].fields_updated == FIELDS_UPDATED & ~bits
    assert nan(after["HIL_SENSOR"], names)
    odometry = after["ODOMETRY"]
    if unit == GYRO:                        # nothing else observes attitude and rates
        assert nan(odometry, ATTITUDE) and all(math.isnan(c) for c in odometry.q)
    else:
        assert finite(odometry, ATTITUDE + HORIZONTAL + VERTICAL)
    assert finite(odometry, HORIZONTAL + VERTICAL)
    assert restored["HIL_SENSOR"].fields_updated == FIELDS_UPDATED
    assert finite(restored["HIL_SENSOR"], names) and finite(restored["ODOMETRY"], ATTITUDE)


def test_gps_off_stops_hil_gps_and_the_state_loses_what_no_sensor_left_observes():
    link = WorldLink("gps:0:off@0.3", "baro:0:off@0.6", "gps:0:ok@0.9")
    datagrams = link.run(120)
    assert gps_steps(datagrams) == [0, 20, 100]     # the fixes of 0.4, 0.6, 0.8 s are not sent
    gps_off, both_off, gps_back = (by_type(datagrams[k])["ODOMETRY"] for k in (40, 70, 95))
    assert nan(gps_off, HORIZONTAL) and finite(gps_off, VERTICAL + ATTITUDE)   # the baro sees z
    assert nan(both_off, HORIZONTAL + VERTICAL) and finite(both_off, ATTITUDE)
    assert finite(gps_back, HORIZONTAL + VERTICAL)
    assert link.log_lines == ["failure gps:0:off@0.3", "failure baro:0:off@0.6",
                              "failure gps:0:ok@0.9"]


def test_stuck_repeats_the_first_sample_after_the_failure_while_the_truth_moves():
    """Drifting north at 2 m/s and climbing at 1 m/s, rolling faster and faster (rotor 4
    above rotor 2): GPS, baro and gyro stuck at 0.3 s."""
    link = WorldLink("gps:0:stuck@0.3", "baro:0:stuck@0.3", "gyro:0:stuck@0.3",
                     velocity_ned_m_s=(2.0, 0.0, -1.0))
    push = [link.hover, link.hover * 0.99, link.hover, link.hover * 1.01]
    sent = [by_type(d) for d in link.run(81, controls=push)]
    fixes = [sent[k]["HIL_GPS"] for k in (20, 40, 60, 80)]
    key = ("lat", "lon", "alt", "vn", "ve", "vd")
    assert [getattr(fixes[0], k) for k in key] != [getattr(fixes[1], k) for k in key]
    assert all([getattr(f, k) for k in key] == [getattr(fixes[1], k) for k in key] for f in fixes[2:])
    held = sent[30]
    for k in (31, 50, 80):
        assert [getattr(sent[k]["HIL_SENSOR"], n) for n in GYRO_FIELDS + BARO_FIELDS] == \
            [getattr(held["HIL_SENSOR"], n) for n in GYRO_FIELDS + BARO_FIELDS]
        odometry = sent[k]["ODOMETRY"]
        assert [getattr(odometry, n) for n in HORIZONTAL + VERTICAL + ATTITUDE] == \
            [getattr(held["ODOMETRY"], n) for n in HORIZONTAL + VERTICAL + ATTITUDE]
    truth = link.sim.truth()
    assert truth.position_ned_m[0] > held["ODOMETRY"].x + 0.9
    assert truth.body_rate_frd_rad_s[0] > held["HIL_SENSOR"].xgyro + 0.1


@pytest.mark.parametrize("unit", [GPS, GYRO, ACCEL, MAG, BARO])
def test_wrong_corrupts_by_the_documented_amount(unit):
    wrong = by_type(WorldLink(f"{UNIT_NAMES[unit]}:0:wrong").run(21)[20])
    right = by_type(WorldLink().run(21)[20])
    s, r = wrong["HIL_SENSOR"], right["HIL_SENSOR"]
    o, ro = wrong["ODOMETRY"], right["ODOMETRY"]
    if unit == GPS:
        dlat = (wrong["HIL_GPS"].lat - right["HIL_GPS"].lat) * 1e-7
        assert math.radians(dlat) * EARTH_RADIUS_M == pytest.approx(50.0, abs=0.02)
        assert o.x - ro.x == pytest.approx(50.0) and (o.y, o.z) == (ro.y, ro.z)
    elif unit == GYRO:
        assert s.xgyro - r.xgyro == pytest.approx(GyroParams().wrong_offset_rad_s[0])
        assert o.rollspeed - ro.rollspeed == pytest.approx(0.1) and o.q == ro.q
    elif unit == ACCEL:
        assert s.xacc - r.xacc == pytest.approx(1.0) and fields(o) == fields(ro)
    elif unit == MAG:
        assert (s.xmag, s.ymag, s.zmag) == pytest.approx((-r.xmag, -r.ymag, -r.zmag))
    else:
        assert s.abs_pressure - r.abs_pressure == pytest.approx(10.0, abs=1e-3)
        assert r.pressure_alt - s.pressure_alt == pytest.approx(87.0, abs=0.5)   # 8.7 m/hPa at 488 m
        assert fields(o) == fields(ro)                                            # the GPS sees z


def test_garbage_is_seeded_noise_within_the_sensors_range():
    def run(seed):
        return WorldLink("gps:0:garbage", "gyro:0:garbage", seed=seed).run(41)
    first, again, other = run(1), run(1), run(2)
    assert first == again and first != other
    fixes = [by_type(first[k])["HIL_GPS"] for k in (0, 20, 40)]
    assert len({f.lat for f in fixes}) == 3
    for f in fixes:
        assert abs(math.radians(f.lat * 1e-7 - 47.397742) * EARTH_RADIUS_M) <= 1000.0
    odometry = [by_type(d)["ODOMETRY"] for d in first]
    assert len({o.x for o in odometry}) == len(odometry)
    assert all(abs(o.x) <= 1000 and abs(o.rollspeed) <= math.radians(2000) for o in odometry)
    assert all(sum(c * c for c in o.q) == pytest.approx(1.0, abs=1e-6) for o in odometry)


def test_slow_delayed_and_intermittent_on_the_gps():
    slow = WorldLink("gps:0:slow").run(220)
    assert gps_steps(slow) == [0, 100, 200]                        # one fix in 5
    delayed = WorldLink("gps:0:delayed", velocity_ned_m_s=(2.0, 0.0, 0.0))
    sent = [by_type(d) for d in delayed.run(101)]
    assert [k for k, m in enumerate(sent) if "HIL_GPS" in m] == [60, 80, 100]
    truth = [by_type(d)["HIL_GPS"] for d in WorldLink(velocity_ned_m_s=(2.0, 0.0, 0.0)).run(101)
             if "HIL_GPS" in by_type(d)]
    assert [sent[k]["HIL_GPS"].lat for k in (60, 80, 100)] == [t.lat for t in truth[:3]]
    assert sent[100]["ODOMETRY"].x == pytest.approx(2.0 * 0.5, abs=1e-4)   # the state of 0.5 s ago
    assert sent[50]["ODOMETRY"].x == 0.0
    assert nan(sent[49]["ODOMETRY"], HORIZONTAL) and finite(sent[49]["ODOMETRY"], VERTICAL)
    intermittent = gps_steps(WorldLink("gps:0:intermittent", seed=3).run(2000))
    assert 30 <= len(intermittent) <= 70                          # about half of 100 fixes
    assert intermittent == gps_steps(WorldLink("gps:0:intermittent", seed=3).run(2000))


@pytest.mark.parametrize("failure_type", [SLOW, INTERMITTENT])
def test_slow_and_intermittent_imu_samples_clear_the_bits_of_the_samples_not_delivered(failure_type):
    sent = [by_type(d)["HIL_SENSOR"] for d in WorldLink(f"gyro:0:{failure_type}").run(100)]
    delivered = [s.fields_updated & GYRO_UPDATED == GYRO_UPDATED for s in sent]
    assert all(finite(s, GYRO_FIELDS) == d for s, d in zip(sent, delivered))
    if failure_type == SLOW:
        assert delivered == [k % 5 == 0 for k in range(100)]
    else:
        assert 30 <= sum(delivered) <= 70


def test_hil_state_quaternion_is_never_corrupted():
    every = ("gps:0:off", "baro:0:garbage", "gyro:0:wrong", "accel:0:stuck", "mag:0:off")
    failed = WorldLink(*every, state_message="hil_state_quaternion").run(30)
    sound = WorldLink(state_message="hil_state_quaternion").run(30)
    for a, b in zip(failed, sound):
        assert fields(by_type(a)["HIL_STATE_QUATERNION"]) == fields(by_type(b)["HIL_STATE_QUATERNION"])
        assert fields(by_type(a)["HIL_SENSOR"]) != fields(by_type(b)["HIL_SENSOR"])


@pytest.mark.parametrize("failure_type", range(8))
def test_the_channel_semantics(failure_type):
    e = FailureEffects()
    channel = FailureChannel((-1.0, -1.0), (1.0, 1.0), (0.5, 0.0), 2.0, e,
                             np.random.default_rng(0))
    channel.failure = failure_type
    out = [channel.apply(k * 100_000, (float(k), -float(k))) for k in range(20)]
    expected = {
        OK: [(float(k), -float(k)) for k in range(20)],
        OFF: [None] * 20,
        STUCK: [(0.0, -0.0)] * 20,
        WRONG: [(2.0 * k + 0.5, -2.0 * k) for k in range(20)],
        SLOW: [(float(k), -float(k)) if k % 5 == 0 else None for k in range(20)],
        DELAYED: [None] * 5 + [(float(k - 5), -float(k - 5)) for k in range(5, 20)],
    }
    if failure_type in expected:
        assert out == expected[failure_type]
    elif failure_type == GARBAGE:
        assert all(-1 <= v <= 1 for o in out for v in o) and len(set(out)) == 20
    else:
        assert {o for o in out if o is not None} <= set(expected[OK]) and None in out


def test_a_repeated_failure_command_does_not_restart_the_channel():
    channel = FailureChannel((-1.0,), (1.0,), (0.0,))
    channel.failure = STUCK
    assert channel.apply(0, (1.0,)) == (1.0,)
    channel.failure = STUCK
    assert channel.apply(1, (2.0,)) == (1.0,)
    channel.failure = OK
    channel.failure = STUCK
    assert channel.apply(2, (3.0,)) == (3.0,)


# ---- motor failures: the plant -------------------------------------------------------------

def lag_integral(t, tau):
    """The integral of 1 - exp(-s / tau) from 0 to t: a step through the rotor lag."""
    return t - tau * (1.0 - math.exp(-t / tau))


@pytest.mark.parametrize("airframe", ["hummingbird", "starmac"])
def test_motor_off_at_hover_pitches_yaws_and_sinks_as_physics_says(airframe):
    """Rotor 1 (front) off, the other three at hover thrust: its thrust decays through the
    rotor lag, T1 = T_h exp(-t / tau), so (eq. 9, 14) the pitch rate is
    -delta T_h / Iyy * lag_integral(t), the yaw rate Kt T_h / Izz * lag_integral(t), and the
    vehicle sinks at g / 4 lag_integral(t) (the tilt's cosine neglected: 1.6 % at 0.1 s)."""
    link = WorldLink("motor:1:off", airframe=airframe)
    phys = link.airframe.physical
    n = round(0.1 / link.airframe.control.Ts_s)
    link.run(n)
    t, T = 0.1, link.hover_N
    m = link.sim.truth()
    w = lag_integral(t, phys.tau_s)
    assert m.body_rate_frd_rad_s[1] == pytest.approx(-phys.delta_m * T / phys.I_b_kg_m2[1] * w, rel=1e-3)
    assert m.body_rate_frd_rad_s[2] == pytest.approx(phys.Kt_m * T / phys.I_b_kg_m2[2] * w, rel=1e-5)
    assert m.velocity_ned_m_s[2] == pytest.approx(G_M_S2 / 4 * w, rel=0.03)
    assert link.sim.rotor_thrust_N[0] == pytest.approx(T * math.exp(-t / phys.tau_s), rel=1e-6)
    assert link.sim.thrust_command_N[0] == 0.0


def test_motor_wrong_halves_the_thrust_and_ok_restores_it():
    link = WorldLink("motor:3:wrong", "motor:3:ok@1.0")
    tau = link.airframe.physical.tau_s
    link.run(50)
    assert link.sim.rotor_thrust_N[2] == pytest.approx(
        link.hover_N * (0.5 + 0.5 * math.exp(-0.5 / tau)), rel=1e-6)
    assert link.sim.rotor_thrust_N[0] == pytest.approx(link.hover_N, rel=1e-7)
    assert link.sim.truth().body_rate_frd_rad_s[1] > 0.5                # the back drops: nose up
    link.run(60)
    assert link.sim.thrust_command_N[2] == pytest.approx(link.hover_N)
    assert link.sim.rotor_thrust_N[2] == pytest.approx(link.hover_N, rel=0.15)


def test_every_motor_off_falls_as_the_thrust_decays():
    link = WorldLink("motor:0:off@0.2")
    link.run(20)
    assert link.sim.truth().velocity_ned_m_s[2] == pytest.approx(0.0, abs=1e-6)
    link.run(30)
    tau = link.airframe.physical.tau_s
    assert link.sim.truth().velocity_ned_m_s[2] == pytest.approx(G_M_S2 * lag_integral(0.3, tau),
                                                                  rel=1e-6)
    assert link.sim.truth().body_rate_frd_rad_s == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_a_hovering_controller_loses_its_attitude_and_altitude_when_a_motor_stops():
    """A PD altitude hold (same command to every rotor) keeps the hover within millimetres;
    with rotor 2 (right) off at 1 s the vehicle rolls over and falls."""
    def fly(*fail):
        link = WorldLink(*fail)
        heights, rolls = [], []
        for _ in range(300):
            m = link.sim.measure()
            z_error, vz = m.position_ned_m[2] + 10.0, m.velocity_ned_m_s[2]
            c = link.hover * (1.0 + 0.5 * z_error + 0.3 * vz)
            link.step(controls=[min(max(c, 0.0), 1.0)] * 4)
            heights.append(-link.sim.truth().position_ned_m[2])
            rolls.append(link.sim.truth().euler_rad[0])
        return np.array(heights), np.array(rolls)
    heights, rolls = fly()
    assert np.abs(heights - 10.0).max() < 1e-3 and np.abs(rolls).max() < 1e-9
    heights, rolls = fly("motor:2:off@1.0")
    assert np.abs(rolls[:100]).max() < 1e-9
    assert np.abs(rolls[100:150]).max() > math.radians(45.0) and heights[-1] < 9.0


# ---- the HIL-link commands ----------------------------------------------------------------

def without_acks(datagram: bytes) -> list:
    return [fields(m) for m in parse(datagram) if m.get_type() != "COMMAND_ACK"]


def test_a_sensor_command_with_step_k_s_answer_acts_as_fail_at_the_next_step():
    by_command = WorldLink()
    by_option = WorldLink("gps:0:garbage@0.11", "gyro:0:wrong@0.11")
    a = by_command.run(10) + [by_command.step(after=by_command.inject(GPS, GARBAGE)
                                              + by_command.inject(GYRO, WRONG))] + by_command.run(30)
    b = by_option.run(41)
    assert [without_acks(d) for d in a] == [without_acks(d) for d in b]
    acks = [(k, m) for k, d in enumerate(a) for m in parse(d) if m.get_type() == "COMMAND_ACK"]
    assert [(k, m.command, m.result) for k, m in acks] == [
        (11, mavlink.MAV_CMD_INJECT_FAILURE, mavlink.MAV_RESULT_ACCEPTED)] * 2
    assert by_command.log_lines == ["failure gps:0:garbage@0.1", "failure gyro:0:wrong@0.1"]


def test_a_motor_command_with_step_k_s_answer_acts_on_step_k():
    by_command, by_option = WorldLink(), WorldLink("motor:2:wrong@0.1")
    by_command.run(10)
    by_command.step(before=by_command.inject(MOTOR, WRONG, 2))
    by_command.run(20)
    by_option.run(31)
    assert by_command.sim.state == by_option.sim.state
    assert by_command.sim.motor_gain == (1.0, 0.5, 1.0, 1.0)


def test_a_command_and_the_answer_in_one_datagram_give_the_same_run_every_time():
    def run(where):
        link = WorldLink(seed=5)
        frames = (link.inject(GPS, INTERMITTENT) + link.inject(MOTOR, OFF, 4)
                  + link.param_set("SIM_BAT_DRAIN", 10.0))
        return link.run(7) + [link.step(**{where: frames})] + link.run(60)
    first = run("before")
    assert run("before") == first
    assert run("after") == first                    # either side of the answer: the same step


@pytest.mark.parametrize("frame, result", [
    (dict(unit=MOTOR, failure_type=STUCK, instance=1), mavlink.MAV_RESULT_UNSUPPORTED),
    (dict(unit=MOTOR, failure_type=OFF, instance=5), mavlink.MAV_RESULT_UNSUPPORTED),
    (dict(unit=GPS, failure_type=OFF, instance=2), mavlink.MAV_RESULT_UNSUPPORTED),
    (dict(unit=mavlink.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, failure_type=OFF),
     mavlink.MAV_RESULT_UNSUPPORTED),
    (dict(unit=0, failure_type=0, params=(math.nan, 1, 0, 0, 0, 0, 0)), mavlink.MAV_RESULT_DENIED),
    (dict(unit=0, failure_type=0, command=mavlink.MAV_CMD_DO_SET_MODE), mavlink.MAV_RESULT_UNSUPPORTED),
    (dict(unit=GPS, failure_type=OFF, target=(1, mavlink.MAV_COMP_ID_SYSTEM_CONTROL)),
     mavlink.MAV_RESULT_ACCEPTED),
    (dict(unit=GPS, failure_type=OFF, target=(2, 0)), None),
    (dict(unit=GPS, failure_type=OFF, target=(1, 1)), None),
])
def test_command_acks(frame, result):
    link = WorldLink()
    link.step(after=link.inject(**frame))
    acks = [m for m in parse(link.step()) if m.get_type() == "COMMAND_ACK"]
    assert [a.result for a in acks] == ([] if result is None else [result])
    sent_gps = "HIL_GPS" in by_type(link.run(19)[-1])          # step 20
    assert sent_gps == (result != mavlink.MAV_RESULT_ACCEPTED)


def test_malformed_command_frames_are_dropped():
    link = WorldLink()
    link.world.handle([(mavlink.MAVLink_param_set_message.id, b"\x00\x00\x80\x7f\x00\x00\xff\xfe\xfd"),
                       (mavlink.MAVLink_command_long_message.id, b"")])
    answers = [m for d in (link.step(after=link.param_set("SIM_X", 1.0)
                                     + link.param_set("SIM_GPS_USED", 3.0)), link.step())
               for m in parse(d) if m.get_type() in ("PARAM_VALUE", "COMMAND_ACK")]
    assert [(m.get_type(), m.to_dict().get("param_id")) for m in answers] == [
        ("COMMAND_ACK", None), ("PARAM_VALUE", "SIM_GPS_USED")]
    assert answers[0].command == 0 and answers[0].result == mavlink.MAV_RESULT_UNSUPPORTED
    assert answers[1].param_value == int32_bits(3)


# ---- SIM_* parameters ---------------------------------------------------------------------

def test_param_set_is_answered_with_the_value_in_force():
    link = WorldLink()
    int32 = mavlink.MAV_PARAM_TYPE_INT32
    frames = (link.param_set("SIM_BAT_DRAIN", 30.0) + link.param_set("SIM_BAT_MIN_PCT", 101.0)
              + link.param_set("SIM_GPS_USED", int32_bits(3), int32)
              + link.param_set("SIM_NOT_OURS", 1.0))
    link.step(after=frames)
    values = [m for m in parse(link.step()) if m.get_type() == "PARAM_VALUE"]
    assert [(v.param_id, v.param_type, v.param_count, v.param_index) for v in values] == [
        ("SIM_BAT_DRAIN", 9, 4, 1), ("SIM_BAT_MIN_PCT", 9, 4, 2), ("SIM_GPS_USED", int32, 4, 3)]
    assert values[0].param_value == 30.0 and values[1].param_value == 50.0     # refused: old value
    assert values[2].param_value == int32_bits(3)                               # INT32 byte-wise
    assert link.log_lines == ["PARAM_SET refused: SIM_BAT_MIN_PCT: 101 is outside [0, 100] %"]
    assert link.world.battery.drain_s == 30.0


def test_sim_gps_used_below_4_means_no_fix():
    link = WorldLink(params=[("SIM_GPS_USED", 3)])
    first = by_type(link.step())
    gps = first["HIL_GPS"]
    assert (gps.fix_type, gps.satellites_visible, gps.eph, gps.epv) == (0, 3, 10000, 10000)
    assert nan(first["ODOMETRY"], HORIZONTAL) and finite(first["ODOMETRY"], VERTICAL)
    link.step(after=link.param_set("SIM_GPS_USED", 12.0))
    link.run(18)
    gps = by_type(link.step())["HIL_GPS"]
    assert (gps.fix_type, gps.satellites_visible, gps.eph) == (3, 12, 100)


# ---- the battery --------------------------------------------------------------------------

def battery(datagram: bytes):
    return by_type(datagram).get("BATTERY_STATUS")


@pytest.mark.parametrize("airframe, every", [("hummingbird", 10), ("starmac", 5)])
def test_battery_status_at_10_hz_of_simulation_time(airframe, every):
    sent = WorldLink(airframe=airframe).run(4 * every)
    assert [k for k, d in enumerate(sent) if battery(d)] == [0, every, 2 * every, 3 * every]
    b = battery(sent[0])
    mass = WorldLink(airframe=airframe).airframe.physical.m_kg
    current_A = 10.0 * mass
    assert b.voltages[0] == round((4 * 4.2 - 0.02 * current_A) * 1000)
    assert list(b.voltages[1:]) == [65535] * 9 and b.current_battery == round(current_A * 100)
    assert (b.id, b.battery_function, b.type, b.charge_state, b.battery_remaining) == (
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 0, 100)
    assert (b.temperature, b.energy_consumed, b.current_consumed) == (32767, -1, 0)


def test_the_battery_drains_with_thrust_to_the_power_1_5_and_stops_at_sim_bat_min_pct():
    def remaining_after(seconds, controls_scale=1.0, params=(), *fail):
        link = WorldLink(*fail, params=[("SIM_BAT_DRAIN", 100.0), ("SIM_BAT_MIN_PCT", 0.0), *params])
        link.run(round(seconds / 0.01), controls=[link.hover * controls_scale] * 4)
        return link.world.battery.soc, battery(link.step())
    soc, status = remaining_after(10.0)
    assert soc == pytest.approx(0.9, abs=1e-9) and status.battery_remaining == 90
    assert status.current_consumed == round(0.1 * 4.89 * 100 / 3.6)
    soc_climb, _ = remaining_after(10.0, 1.2)
    assert 1.0 - soc_climb == pytest.approx(0.1 * 1.2 ** 1.5, rel=0.01)     # through the rotor lag
    soc_three, _ = remaining_after(10.0, 1.0, (), "motor:4:off")
    assert 1.0 - soc_three == pytest.approx(0.1 * 0.75, rel=0.01)          # the thrust produced
    soc_floor, status = remaining_after(20.0, 1.0, [("SIM_BAT_MIN_PCT", 85.0)])
    assert soc_floor == 0.85 and status.battery_remaining == 85
    link = WorldLink(params=[("SIM_BAT_DRAIN", 10.0)])
    link.run(600)
    assert link.world.battery.soc == 0.5                                   # PX4's default floor
    link.step(after=link.param_set("SIM_BAT_MIN_PCT", 70.0))
    assert [battery(d).battery_remaining for d in link.run(10) if battery(d)] == [70]  # recharged


def test_battery_failures_and_sim_bat_enable():
    sent = WorldLink("battery:0:wrong@0.1", "battery:0:off@0.2", "battery:0:ok@0.3").run(40)
    statuses = [battery(sent[k]) for k in (0, 10, 20, 30)]
    assert statuses[0].battery_remaining == 100 and statuses[2] is None
    assert (statuses[1].voltages[0], statuses[1].battery_remaining) == (14000, 0)
    assert statuses[1].current_consumed == pytest.approx(4.89 * 60 / 3.6, abs=1)  # the whole capacity
    assert statuses[3].battery_remaining >= 99 and statuses[3].voltages[0] > 16000
    disabled = WorldLink(params=[("SIM_BAT_ENABLE", 0)])
    assert not any(battery(d) for d in disabled.run(30))
