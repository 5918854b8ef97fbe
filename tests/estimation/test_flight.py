"""The estimator in flight: the simulator's truth through sim.sensors into autopilot.estimation,
flown in process (tests/estimation/flying.py). The bounds are stated in docs/estimation.md,
section 6, with the errors measured over three seeds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from autopilot.estimation import EstimatorConfig, EstimatorFlags as F
from sim.sensors import (FAILURE_GARBAGE, FAILURE_OFF, FAILURE_OK, FAILURE_STUCK, FAILURE_WRONG,
                         SensorParams)

from .flying import fly

ALIGN_S = 12.0
HECTOPASCAL_M = 8.3          # metres of altitude per hPa near 500 m AMSL (ISA)


def failure(unit: str, mode: int, start_s: float, stop_s: float = float("inf")):
    """A hook that sets ``unit``'s failure to ``mode`` over ``start_s <= t < stop_s``."""
    def hook(t, sensors, estimator):
        getattr(sensors, unit).failure = mode if start_s <= t < stop_s else FAILURE_OK
    return hook


@pytest.mark.parametrize("airframe", ["hummingbird", "starmac"])
def test_paper_flight_estimation_error_stays_within_bounds(airframe):
    """Default (realistic) sensors, the controller on the truth, the estimator alongside.
    Position is compared with the truth and with the truth plus the receiver's own slowly
    wandering error, which the estimate follows by design (GNSS is the height reference).
    The bounds hold for seeds 1 to 6 on both airframes (docs/estimation.md, section 6); the
    attitude bounds are set by a turn-on accel bias, indistinguishable from tilt until the
    heading turns (roll error = b_y / g: 2.5 deg for seed 5's 0.42 m/s^2)."""
    run = fly(airframe, seed=1)
    assert run.status_at(ALIGN_S).ready
    dp, dv, de = run.errors(ALIGN_S)
    gps = run.arrays(ALIGN_S)["gps_error"]
    assert np.hypot(dp[:, 0], dp[:, 1]).max() < 1.8
    assert np.hypot(*(dp - gps)[:, :2].T).max() < 0.6
    assert np.abs((dp - gps)[:, 2]).max() < 1.5
    assert np.abs(dp[:, 2]).max() < np.abs(gps[:, 2]).max() + 0.3
    assert np.abs(dv[:, :2]).max() < 0.2 and np.abs(dv[:, 2]).max() < 0.15
    assert np.sqrt(np.mean(dv ** 2, axis=0)).max() < 0.04
    assert np.abs(de[:, :2]).max() < 3.0 and np.abs(de[:, 2]).max() < 6.0            # degrees
    assert np.sqrt(np.mean(de ** 2, axis=0)).max() < 2.0
    e = run.estimator.status()
    assert e.flags == (F.ATTITUDE | F.VELOCITY_HORIZ | F.VELOCITY_VERT | F.POS_HORIZ_REL
                       | F.POS_HORIZ_ABS | F.POS_VERT_ABS | F.PRED_POS_HORIZ_REL
                       | F.PRED_POS_HORIZ_ABS)
    assert all(h.healthy for h in e.health.values())
    np.testing.assert_allclose(e.gyro_bias_rad_s, run.sensors.gyro.bias, atol=5e-4)
    np.testing.assert_allclose(e.accel_bias_m_s2, run.sensors.accel.bias, atol=0.05)


def test_known_constant_biases_are_estimated():
    """Gyro biases are observable at once; accel z through the height and vertical velocity;
    accel x and y only as the heading turns (the paper flight's yaw sine)."""
    p = SensorParams()
    gyro = replace(p.gyro, bias_rad_s=(0.02, -0.015, 0.01), bias_turn_on_rad_s=0.0,
                   bias_random_walk_rad_s2_rthz=0.0)
    accel = replace(p.accel, bias_m_s2=(0.15, -0.1, 0.3), bias_turn_on_m_s2=0.0,
                    bias_random_walk_m_s3_rthz=0.0)
    run = fly("hummingbird", sensor_params=replace(p, gyro=gyro, accel=accel), seed=4)
    early, late = run.status_at(30.0), run.estimator.status()
    np.testing.assert_allclose(early.gyro_bias_rad_s, gyro.bias_rad_s, atol=1.5e-3)
    assert early.accel_bias_m_s2[2] == pytest.approx(0.3, abs=0.02)
    np.testing.assert_allclose(late.gyro_bias_rad_s, gyro.bias_rad_s, atol=3e-4)
    np.testing.assert_allclose(late.accel_bias_m_s2, accel.bias_m_s2, atol=0.02)
    sigma_early, sigma_late = (np.sqrt(np.diag(e.covariance))[12:14] for e in (early, late))
    assert sigma_late.max() < 0.5 * sigma_early.min()        # the turning made them observable


def test_a_10_s_gps_outage_in_hover_dead_reckons_then_recovers():
    run = fly("hummingbird", duration_s=40.0, hook=failure("gps", FAILURE_OFF, 40.0, 50.0), seed=5)
    before, dead, lost, back = (run.status_at(t) for t in (39.5, 42.0, 46.0, 52.0))
    assert F.PRED_POS_HORIZ_REL in before.flags and not before.dead_reckoning
    # dead reckoning once GNSS times out (1 s): still valid, no horizontal aiding
    assert dead.dead_reckoning and dead.pos_horiz_valid and not dead.gps_fusion
    assert F.POS_HORIZ_REL in dead.flags and F.PRED_POS_HORIZ_REL not in dead.flags
    assert "GPS not fused: no GPS data" in dead.reason
    # past EKF2_NOAID_TOUT (5 s): horizontal position invalid, a fake position fused
    assert not lost.pos_horiz_valid and F.POS_HORIZ_REL not in lost.flags
    assert F.CONST_POS_MODE in lost.flags and F.ATTITUDE in lost.flags
    assert lost.vertical_valid                        # the barometer holds the height
    assert back.ready and back.flags == before.flags
    dp, dv, de = run.errors(40.0, 50.0)
    gps = run.arrays(40.0, 50.0)["gps_error"]
    drift = np.hypot(*(dp - gps)[:, :2].T)             # from where GNSS had put the estimate
    assert drift.max() < 1.5 and np.abs(dv).max() < 0.3 and np.abs(de).max() < 3.0
    dp, _, _ = run.errors(51.0)
    gps = run.arrays(51.0)["gps_error"]
    assert np.hypot(*(dp - gps)[:, :2].T).max() < 0.4   # recovered within a second


def test_arming_is_refused_until_aligned_and_aided_with_the_reason():
    run = fly("hummingbird", duration_s=0.0, every=1, seed=2)
    reasons = {e.reason for t, e in run.statuses if t < 10.0}
    assert {"estimator: aligning", "estimator: tilt not aligned"} <= reasons
    assert any("EKF2_REQ_GPS_H" in r for r in reasons)
    assert not any(e.ready for t, e in run.statuses if t < 10.0)       # EKF2_REQ_GPS_H = 10 s
    ready_s = next(t for t, e in run.statuses if e.ready)
    assert ready_s < 11.0 and all(e.ready for t, e in run.statuses if t >= ready_s)
    assert run.status_at(ready_s).flags & F.POS_HORIZ_ABS


@pytest.mark.parametrize("gps,reason", [
    (dict(satellites_used=5), "5 satellites, EKF2_REQ_NSATS 6"),
    (dict(satellites_used=3), "no 3D fix (fix type 0)"),
    (dict(cep_m=4.0), "eph 3.4 m > EKF2_REQ_EPH 3 m"),
])
def test_a_poor_gps_keeps_the_estimator_from_being_ready(gps, reason):
    p = SensorParams()
    run = fly("hummingbird", duration_s=0.0, sensor_params=replace(p, gps=replace(p.gps, **gps)))
    e = run.estimator.status()
    assert not e.ready and e.reason == f"estimator: GPS not fused: {reason}"
    assert F.POS_HORIZ_ABS not in e.flags and F.CONST_POS_MODE in e.flags


def test_a_gps_jump_is_rejected_and_reported_then_believed_after_the_reset_timeout():
    run = fly("hummingbird", duration_s=28.0, hook=failure("gps", FAILURE_WRONG, 30.0), seed=6)
    jump = SensorParams().gps.wrong_offset_ned_m[0]          # 50 m north
    before, rejected = run.status_at(29.8), run.status_at(33.0)
    assert F.GPS_GLITCH not in before.flags and F.GPS_GLITCH in rejected.flags
    gps = rejected.health["gps"]
    assert gps.rejected and not gps.healthy and gps.reason == "GNSS pos rejected"
    assert gps.innovation[3] == pytest.approx(jump, abs=1.0)
    assert rejected.pos_horiz_test_ratio > 1.0 and rejected.vel_test_ratio < 1.0
    dp, _, _ = run.errors(30.0, 36.9)
    assert np.abs(dp[:, 0]).max() < 1.0                      # the estimate did not follow
    reset = run.status_at(40.0)                            # PX4's reset_timeout_max: 7 s
    assert reset.reset_counter > rejected.reset_counter and F.GPS_GLITCH not in reset.flags
    assert reset.zeta_ned_m[0] == pytest.approx(jump + run.true_position[-1][0], abs=1.5)


@pytest.mark.parametrize("airframe,bound_m", [("hummingbird", 1.2), ("starmac", 1.7)])
def test_the_controller_flies_the_paper_flight_on_the_estimate(airframe, bound_m):
    """Closed loop from the end of alignment through the step to (2, 0, -1) at 10 s: the
    vehicle holds the estimate on the setpoint, so the truth is off by the receiver's error.
    On the truth the same segment tracks within 1.05 m (Hummingbird) and 1.44 m (STARMAC)."""
    run = fly(airframe, duration_s=35.0, estimate_from_s=ALIGN_S, seed=7)
    a = run.arrays(ALIGN_S)
    assert np.linalg.norm(a["setpoint"] - a["true_position"], axis=1).max() < bound_m
    settled = run.arrays(ALIGN_S + 30.0)
    truth_off = settled["true_position"] - settled["setpoint"] + settled["gps_error"]
    assert np.abs(truth_off).max() < 0.5
    assert np.abs(np.degrees(settled["true_euler"][:, :2])).max() < 3.0
    assert run.estimator.ready


@pytest.mark.parametrize("hgt_ref", [0, 1])
def test_the_height_follows_its_reference(hgt_ref):
    """EKF2_HGT_REF = 1: the height follows GNSS (and its wander); 0: the barometer (and its
    drift), the GNSS height not fused."""
    config = None if hgt_ref else EstimatorConfig(hgt_ref=0, mag_decl_deg=3.48)
    run = fly("hummingbird", config=config, seed=1)
    dp, dv, _ = run.errors(ALIGN_S)
    a = run.arrays(ALIGN_S)
    if hgt_ref:
        assert np.abs(dp[:, 2] - a["gps_error"][:, 2]).max() < 1.6
    else:
        baro_drift_m = run.sensors.baro.drift_hPa * HECTOPASCAL_M
        assert abs(dp[-1, 2] - baro_drift_m) < 0.3
        assert np.abs(dp[:, 2]).max() < 1.0 < np.abs(a["gps_error"][:, 2]).max()
    assert np.abs(dv[:, 2]).max() < 0.15


def test_sensor_failures_reach_the_estimate():
    cases = [
        ("gyro", FAILURE_STUCK, lambda e: not e.attitude_valid and F.ATTITUDE not in e.flags
         and e.health["imu"].reason == "gyro stuck"),
        ("gyro", FAILURE_GARBAGE, lambda e: not e.attitude_valid
         and e.reason == "estimator: attitude not valid (gyro clipping)"),
        ("accel", FAILURE_STUCK, lambda e: F.ACCEL_ERROR in e.flags and e.health["imu"].stuck),
        ("accel", FAILURE_GARBAGE, lambda e: F.ACCEL_ERROR in e.flags and not e.ready),
        ("mag", FAILURE_GARBAGE, lambda e: e.attitude_valid),
        ("mag", FAILURE_WRONG, lambda e: e.health["mag"].rejected and e.attitude_valid),
        ("mag", FAILURE_OFF, lambda e: not e.health["mag"].present and e.ready),
        ("baro", FAILURE_OFF, lambda e: e.health["baro"].timed_out and e.vertical_valid),
        ("baro", FAILURE_GARBAGE, lambda e: e.health["baro"].rejected and e.vertical_valid),
        ("gps", FAILURE_GARBAGE, lambda e: F.GPS_GLITCH in e.flags and not e.pos_horiz_valid),
    ]
    for unit, mode, check in cases:
        run = fly("hummingbird", duration_s=14.0, hook=failure(unit, mode, 20.0), seed=8)
        assert run.status_at(19.9).ready, (unit, mode)
        e = run.status_at(25.5)
        assert check(e), (unit, mode, e.flags, e.reason, e.health)
    run = fly("hummingbird", duration_s=14.0, hook=failure("mag", FAILURE_GARBAGE, 20.0), seed=8)
    rejected = [e.health["mag"].rejected for t, e in run.statuses if t > 20.0]
    assert np.mean(rejected) > 0.5                      # most garbage headings fail the gate
    _, _, de = run.errors(20.0)
    assert np.abs(de[:, 2]).max() < 5.0                 # and the heading holds
