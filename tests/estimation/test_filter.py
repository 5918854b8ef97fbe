"""The error-state EKF on synthetic samples: kinematics, covariance algebra, gating,
alignment, delayed fusion, flags, and the numpy path against the compiled one."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.estimation import Estimator, EstimatorConfig, EstimatorFlags, GpsFix
from autopilot.estimation import kernel as k
from autopilot.state_source import Validity

G = 9.80665
TS = 0.01
FIELD_NED = (0.215, 0.013, 0.433)        # about the WMM field at Zurich, gauss
DECL_DEG = math.degrees(math.atan2(FIELD_NED[1], FIELD_NED[0]))
REPO = Path(__file__).resolve().parents[2]


def rotation(roll, pitch, yaw):
    x = np.zeros(k.N_X)
    x[0:4] = _quaternion(roll, pitch, yaw)
    return k.rotation(x)


def _quaternion(roll, pitch, yaw):
    cr, sr, cp, sp = math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def still(roll=0.0, pitch=0.0, yaw=0.0):
    """IMU and magnetometer of a vehicle at rest in this attitude."""
    R = rotation(roll, pitch, yaw)
    return (0.0, 0.0, 0.0), tuple(R.T @ (0.0, 0.0, -G)), tuple(R.T @ FIELD_NED)


def synthetic(est, duration_s, velocity=(0.0, 0.0, 0.0), t0=0.0, attitude=(0.0, 0.0, 0.0),
              gps_latency_s=0.0, start=(0.0, 0.0, 0.0)):
    """Constant velocity in a constant attitude, perfect sensors: baro and mag at 50 Hz,
    GPS at 5 Hz delivered ``gps_latency_s`` after the instant it describes."""
    gyro, accel, mag = still(*attitude)
    n = round(duration_s / TS)
    for i in range(n):
        t = t0 + i * TS
        p = [s + v * t for s, v in zip(start, velocity)]
        gps = None
        step = round(t / TS)
        if step % 20 == 0 and t >= gps_latency_s:
            ts = t - gps_latency_s
            gps = GpsFix(tuple(s + v * ts for s, v in zip(start, velocity)), velocity, eph_m=0.5,
                         epv_m=0.8)
        est.step(t, gyro, accel, mag if step % 2 == 0 else None,
                 488.0 - p[2] if step % 2 == 0 else None, gps)
    return t0 + n * TS


def config(**kw):
    return EstimatorConfig(mag_decl_deg=DECL_DEG, **kw)


def test_flags_are_mavlinks_estimator_status_flags():
    for flag in EstimatorFlags:
        assert flag.value == getattr(mavlink, f"ESTIMATOR_{flag.name}"), flag


@pytest.mark.parametrize("attitude_deg", [(0, 0, 0), (5, -3, 40), (-8, 6, -150), (2, 2, 179)])
def test_alignment_takes_tilt_from_gravity_and_heading_from_the_field(attitude_deg):
    attitude = tuple(math.radians(a) for a in attitude_deg)
    est = Estimator(config())
    assert not est.ready and "aligning" in est.reason
    synthetic(est, 1.2, attitude=attitude)
    assert est.initialised and est.yaw_align
    eta = est.status().eta_rad
    np.testing.assert_allclose(np.degrees(eta), attitude_deg, atol=1e-6)


def test_without_a_magnetometer_the_heading_is_not_aligned_and_arming_is_refused():
    est = Estimator(config(req_gps_h_s=1.0))
    gyro, accel, _ = still()
    for i in range(600):
        t = i * TS
        est.step(t, gyro, accel, None, 488.0,
                 GpsFix((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) if i % 20 == 0 else None)
    assert est.initialised and not est.yaw_align
    assert not est.ready and "heading not aligned" in est.reason
    assert not est.gps_fusion                      # GNSS waits for the heading


def test_predict_integrates_constant_acceleration_and_rotation_exactly():
    est = Estimator(config())
    synthetic(est, 1.2)
    x0 = est.x.copy()
    est.P[:, :] = 0.0
    est._noise[:] = 0.0
    t = est.t_s
    for i in range(100):                 # 1 s at 1 m/s^2 north, level, no rotation
        est.predict(t + (i + 1) * TS, (0.0, 0.0, 0.0), (1.0, 0.0, -G))
    np.testing.assert_allclose(est.x[k.X_V:k.X_V + 3] - x0[k.X_V:k.X_V + 3], (1.0, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(est.x[k.X_P:k.X_P + 3] - x0[k.X_P:k.X_P + 3], (0.5, 0.0, 0.0), atol=1e-12)
    for i in range(200):                 # 2 s at 0.5 rad/s about body z
        est.predict(t + 1.0 + (i + 1) * TS, (0.0, 0.0, 0.5), (0.0, 0.0, -G))
    assert est.status().eta_rad[2] == pytest.approx(1.0, abs=1e-12)
    assert np.all(est.P == 0.0)          # no noise, no uncertainty: nothing grows


def test_covariance_prediction_is_f_p_f_transpose_plus_q():
    """The kernel's structured product against a dense F built from Sola's blocks."""
    rng = np.random.default_rng(1)
    A = rng.standard_normal((k.N_E, k.N_E))
    P = A @ A.T
    x = np.zeros(k.N_X)
    x[0:4] = _quaternion(0.3, -0.2, 1.1)
    x[10:16] = rng.standard_normal(6) * 0.01
    w, f, dt = np.array((0.2, -0.4, 0.7)), np.array((0.5, 1.5, -9.0)), 0.01
    noise = np.array((0.015, 0.35, 0.001, 0.003, 0.13))
    R = k.rotation(x)
    F = np.eye(k.N_E)
    wb, fb = w - x[10:13], f - x[13:16]
    F[0:3, 0:3] -= k.skew(*(wb * dt))
    F[0:3, 9:12] = -dt * np.eye(3)
    F[3:6, 0:3] = -dt * R @ k.skew(*fb)
    F[3:6, 12:15] = -dt * R
    F[6:9, 3:6] = dt * np.eye(3)
    Q = np.diag([(dt * noise[0]) ** 2] * 3 + [(dt * noise[1]) ** 2] * 3 + [0.0] * 3
                + [(dt * noise[2]) ** 2] * 3 + [(dt * noise[3]) ** 2] * 3 + [noise[4] ** 2 * dt])
    expected = F @ P @ F.T + Q
    hist = np.zeros((4, k.N_H))
    k.predict(x, P, np.eye(k.N_E), np.zeros((k.N_E, k.N_E)), *w, *f, dt, noise, hist, 2, 5.0)
    np.testing.assert_allclose(P, expected, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(hist[2], [5.0, *x[7:10], *x[4:7]])


def test_heading_jacobian_is_the_derivative_of_yaw():
    rng = np.random.default_rng(2)
    H = np.zeros(k.N_E)
    for _ in range(20):
        x = np.zeros(k.N_X)
        x[0:4] = _quaternion(*rng.uniform(-0.6, 0.6, 2), rng.uniform(-math.pi, math.pi))
        k.heading_innovation(x, 0.2, 0.0, 0.4, 0.0, H)
        for axis in range(3):
            d = np.zeros(3)
            d[axis] = 1e-6
            y = x.copy()
            k.rotate_quaternion(y, *d)
            yaw = [math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
                   for q in (x, y)]
            assert (yaw[1] - yaw[0]) / 1e-6 == pytest.approx(H[axis], abs=1e-5)
        assert not H[3:].any()


def test_fusion_gates_on_the_test_ratio_and_updates_as_a_kalman_filter():
    x = np.zeros(k.N_X)
    x[0] = 1.0
    P = np.diag(np.full(k.N_E, 4.0))
    P[6, 3] = P[3, 6] = 1.0                     # position N correlated with velocity N
    H = np.zeros(k.N_E)
    H[6] = 1.0
    hist = np.zeros((3, k.N_H))
    before = (x.copy(), P.copy())
    S, ratio = k.fuse(x, P, H, 12.0, 5.0, 3.0, False, hist, 0.4, 2.0)   # |12| > 3 sqrt(9)
    assert S == 9.0 and ratio == pytest.approx(144.0 / 81.0)
    np.testing.assert_array_equal(x, before[0])
    np.testing.assert_array_equal(P, before[1])
    S, ratio = k.fuse(x, P, H, 6.0, 5.0, 3.0, False, hist, 0.4, 2.0)
    assert ratio == pytest.approx(36.0 / 81.0)
    assert x[k.X_P] == pytest.approx(6.0 * 4.0 / 9.0) and x[k.X_V] == pytest.approx(6.0 / 9.0)
    assert P[6, 6] == pytest.approx(4.0 - 16.0 / 9.0) and P[3, 6] == pytest.approx(1.0 - 4.0 / 9.0)
    np.testing.assert_allclose(hist[:, 1], x[k.X_P])        # the history moved with the state
    np.testing.assert_allclose(hist[:, 4], x[k.X_V])


@pytest.mark.parametrize("delay_ms,lag_m", [(110.0, 0.0), (0.0, 0.55)])
def test_gps_is_fused_against_the_state_at_its_measurement_time(delay_ms, lag_m):
    """Flying north at 5 m/s, a fix delivered 110 ms after its instant is 0.55 m behind:
    with EKF2_GPS_DELAY = 110 the estimate is where the vehicle is, without it the
    estimate lags by v x delay (and its innovations are nil either way)."""
    est = Estimator(config(req_gps_h_s=1.0, gps_delay_ms=delay_ms))
    t = synthetic(est, 5.0, velocity=(5.0, 0.0, 0.0), gps_latency_s=0.11)
    assert est.gps_fusion
    t = synthetic(est, 5.0, velocity=(5.0, 0.0, 0.0), t0=t, gps_latency_s=0.11)
    assert abs(est.status().health["gps"].innovation[3]) < 0.01
    north_error = est.x[k.X_P] - 5.0 * (t - TS)
    assert north_error == pytest.approx(-lag_m, abs=0.02)


def test_gps_checks_hold_gnss_aiding_off_with_the_reason():
    est = Estimator(config(req_gps_h_s=2.0))
    gyro, accel, mag = still()
    reasons = []
    for i in range(500):
        t = i * TS
        fix = GpsFix((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), satellites_used=5) if i % 20 == 0 else None
        est.step(t, gyro, accel, mag if i % 2 == 0 else None, 488.0, fix)
        reasons.append(est.reason)
    assert not est.ready and est.reason == "estimator: GPS not fused: 5 satellites, EKF2_REQ_NSATS 6"
    assert "estimator: aligning" in reasons and "estimator: tilt not aligned" in reasons


def test_a_stuck_gyro_invalidates_the_attitude():
    est = Estimator(config(req_gps_h_s=1.0))
    t = synthetic(est, 12.0)
    assert est.ready and est.status().flags & EstimatorFlags.ATTITUDE
    accel = still()[1]
    for i in range(30):                          # the accelerometer moves, the gyro does not
        est.predict(t + i * TS, (0.01, 0.02, 0.03), (accel[0] + 1e-3 * (i % 3), accel[1], accel[2]))
    e = est.status()
    assert not e.attitude_valid and not e.flags & EstimatorFlags.ATTITUDE
    assert e.health["imu"].stuck and e.health["imu"].reason == "gyro stuck"
    assert not est.ready and est.reason == "estimator: IMU stuck"
    assert est.validity() == Validity(attitude=False, horizontal_velocity=True,
                                      horizontal_position=True, vertical=True)


def test_the_height_reference_is_a_parameter_with_px4s_values():
    with pytest.raises(ValueError, match="EKF2_HGT_REF must be 0 .* or 1"):
        Estimator(config(hgt_ref=2))
    est = Estimator(config(req_gps_h_s=1.0))
    synthetic(est, 3.0)
    assert est.P[k.E_BB, k.E_BB] > 0.0              # GNSS reference: the baro offset is learnt
    est.configure(config(hgt_ref=0))
    assert est.P[k.E_BB, k.E_BB] == 0.0 and not est.P[k.E_BB].any()   # baro: it is the datum


def test_repeated_or_earlier_samples_do_not_propagate():
    est = Estimator(config())
    synthetic(est, 2.0)
    x = est.x.copy()
    est.predict(est.t_s, (1.0, 1.0, 1.0), (5.0, 5.0, 5.0))
    est.predict(est.t_s - 0.5, (1.0, 1.0, 1.0), (5.0, 5.0, 5.0))
    np.testing.assert_array_equal(est.x, x)


_SCRIPT = """
import json, sys
sys.path.insert(0, {repo!r})
from tests.estimation.test_filter import config, synthetic
from autopilot.estimation import Estimator, NUMBA
est = Estimator(config(req_gps_h_s=1.0))
synthetic(est, 3.0, velocity=(1.0, -0.5, 0.2), gps_latency_s=0.11)
print(json.dumps({{"numba": NUMBA, "x": est.x.tolist(), "P": est.P.tolist()}}))
"""


def test_the_numpy_path_computes_what_numba_computes():
    script = _SCRIPT.format(repo=str(REPO))
    out = {}
    for flag in ("0", "1"):
        env = dict(os.environ, SECTORPILOT_NO_NUMBA=flag)
        done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                              text=True, timeout=300, check=True)
        out[flag] = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["1"]["numba"] is False
    np.testing.assert_allclose(out["0"]["x"], out["1"]["x"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(out["0"]["P"], out["1"]["P"], rtol=0, atol=1e-12)


def test_the_parameter_table_does_not_load_numba():
    """The EKF2 parameters come from EstimatorConfig; only the filter itself loads numba
    (about 100 MB resident), so a vehicle on the ground truth does not pay for it."""
    code = ("import sys; from airframes import load_airframe; from autopilot.params import "
            "ParamStore; from autopilot.estimation import EstimatorConfig; "
            "ParamStore(load_airframe('hummingbird')).build(EstimatorConfig); "
            "print('numba' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True, cwd=REPO)
    assert done.stdout.strip() == "False"
