"""The paper's flight with the estimator as the state source (run_verification(...,
state_source="estimator")): the sensors of sim/sensors.py sampled from the truth feed the EKF,
which aligns on the ground; the controller flies the estimate. Seeded, deterministic (seed 0,
the default of `sectorpilot verify`). The bounds and why are in docs/estimation.md, section 6
("In the loop") and docs/verification.md ("Table II with the estimator in the loop"); they
hold for seeds 0 to 5 on both airframes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.estimation import EstimatorFlags as F
from autopilot.flights import load_flight
from autopilot.params import ParamStore
from sim.sensors import FAILURE_OFF, SensorParams
from verification.run import ESTIMATOR, SensorFailure, run_verification

PAPER = load_flight("paper")
OUTAGE_S = (35.0, 45.0)          # GPS off over 10 s of the hover at (2, 0, -1)


@pytest.fixture(scope="module")
def flights():
    """The paper flight on the estimator and on the ground truth, both airframes, seed 0."""
    cache = {}

    def get(name: str, source: str = ESTIMATOR, **kwargs):
        key = (name, source, tuple(sorted((k, repr(v)) for k, v in kwargs.items())))
        if key not in cache:
            cache[key] = run_verification(load_airframe(name), PAPER, seed=0, state_source=source,
                                          **kwargs)
        return cache[key]
    return get


def horizontal(e: np.ndarray) -> np.ndarray:
    return np.hypot(e[:, 0], e[:, 1])


@pytest.mark.parametrize("airframe", ["starmac", "hummingbird"])
def test_estimation_error_stays_within_the_bounds_the_sensors_set(flights, airframe):
    """Position against the truth and against the receiver's own slowly wandering error (which
    the estimate follows by design); the height against the truth (the barometer is the
    height reference: its drift, sigma 0.5 m, tau 30 min, is about 0.25 m after 3.7 min);
    velocity against GNSS's 0.05 m/s (N, E) and 0.1 m/s (D) per 5 Hz fix; attitude against
    the turn-on accelerometer bias (sigma 0.196 m/s^2, indistinguishable from tilt, b / g =
    1.1 deg per sigma, until the yaw sweep makes it observable)."""
    r = flights(airframe)
    assert r.stable and r.state_source == ESTIMATOR
    e = r.estimation
    assert 10.0 < e.align_s < 10.2 and e.takeoff_s == pytest.approx(10.0)
    assert e.landed_s == 0.0
    dp, dv, de = e.errors(np.array(r.trace.zeta_ned_m))
    gps = np.array(e.gps_error_ned_m)
    assert len(dp) == len(r.trace.t_s) == round(PAPER.duration_s / r.airframe.control.Ts_s)
    assert horizontal(dp - gps).max() < 0.6
    assert horizontal(dp).max() < horizontal(gps).max() + 0.6
    assert np.abs(dp[:, 2]).max() < 1.0
    assert horizontal(dv).max() < 0.25 and np.abs(dv[:, 2]).max() < 0.15
    assert np.sqrt(np.mean(dv ** 2, axis=0)).max() < 0.04
    deg = np.degrees(de)
    assert np.abs(deg[:, :2]).max() < 3.0 and np.abs(deg[:, 2]).max() < 6.0
    assert np.sqrt(np.mean(deg ** 2, axis=0)).max() < 2.0
    # the summary carries the same numbers
    s = r.estimation_errors()
    assert s["position_ned_m"]["max"] == pytest.approx(np.abs(dp).max(axis=0).tolist())
    assert s["euler_rad"]["rms"] == pytest.approx(np.sqrt(np.mean(de ** 2, axis=0)).tolist())
    final = e.statuses[-1]
    assert final.ready and all(h.healthy for h in final.health.values())


@pytest.mark.parametrize("airframe", ["starmac", "hummingbird"])
def test_the_biases_converge_to_the_simulators(flights, airframe):
    """The estimator starts with zero biases; the sensors' turn-on biases are 0.5 deg/s and
    0.196 m/s^2 (1 sigma, per axis). At the end the estimate is within 5e-4 rad/s and
    0.05 m/s^2 of the simulator's bias, and the gyro's within a tenth of the bias itself."""
    r = flights(airframe)
    bg, ba = (np.array(v) for v in (r.estimation.gyro_bias_error_rad_s, r.estimation.accel_bias_error_m_s2))
    assert np.abs(bg).max() < 5e-4 and np.abs(ba).max() < 0.05
    final = r.estimation.statuses[-1]
    true_gyro = np.array(final.gyro_bias_rad_s) - bg
    assert np.linalg.norm(bg) < 0.1 * np.linalg.norm(true_gyro)
    true_accel = np.array(final.accel_bias_m_s2) - ba
    assert np.linalg.norm(ba) < 0.5 * np.linalg.norm(true_accel)


@pytest.mark.parametrize("airframe", ["starmac", "hummingbird"])
def test_a_10_s_gps_outage_in_hover_drifts_within_the_bound_and_recovers(flights, airframe):
    """GPS off from 35 to 45 s (hover at (2, 0, -1)). Dead reckoning on a residual horizontal
    specific-force error eps drifts 0.5 eps t^2: with eps up to 0.05 m/s^2 (the bias bound
    above) 2.5 m and 0.5 m/s after 10 s. From 5 s (EKF2_NOAID_TOUT) the position is invalid
    and a fake position holds the estimate. When the fixes return the estimator resets to
    them: the position error (against the receiver) is back under the flight's 0.6 m within
    1 s and stays there."""
    start, stop = OUTAGE_S
    r = flights(airframe, sensor_failures=(SensorFailure("gps", FAILURE_OFF, start, stop),))
    assert r.stable
    e = r.estimation
    t = np.array(r.trace.t_s)
    dp, dv, de = e.errors(np.array(r.trace.zeta_ned_m))
    own = horizontal(dp - np.array(e.gps_error_ned_m))
    before, during = (t >= start - 10.0) & (t < start), (t >= start) & (t < stop)
    assert own[before].max() < 0.6
    assert own[during].max() < 2.5
    assert own[during].max() > 2.0 * own[before].max()        # it did drift: the GPS was off
    assert horizontal(dv)[during].max() < 0.5
    assert np.abs(np.degrees(de[during])[:, :2]).max() < 3.0
    assert own[t >= stop + 1.0].max() < 0.6

    aided, dead, lost, back = (e.status_at(s) for s in (start - 0.5, start + 2.0, start + 6.0, stop + 1.0))
    assert abs(back.time_s - dead.time_s - (stop + 1.0 - start - 2.0)) < 0.5
    assert aided.ready and not aided.dead_reckoning
    assert dead.dead_reckoning and dead.pos_horiz_valid and not dead.gps_fusion
    assert not lost.pos_horiz_valid and F.CONST_POS_MODE in lost.flags and lost.vertical_valid
    assert back.ready and back.reset_counter == aided.reset_counter + 1


@pytest.mark.parametrize("airframe,violated", [("starmac", {"position"}), ("hummingbird", set())])
def test_table_ii_with_the_estimator_in_the_loop(flights, airframe, violated):
    """Pinned, seed 0 (docs/verification.md): the STARMAC position loop, at margin 0.91 on the
    ground truth, is pushed out of its sector (1.20) by the IMU's noise and biases entering the
    estimate between fixes; every other loop of both airframes satisfies Corollary 1."""
    from verification.schema import LOOP_NAMES
    r, truth = flights(airframe), flights(airframe, "ground-truth")
    status = {LOOP_NAMES[x.loop]: x.status.key for x in r.reports}
    assert {loop for loop, s in status.items() if s == "violated"} == violated
    assert all(s in ("satisfied", "violated") for s in status.values())
    assert all(x.status.key == "satisfied" for x in truth.reports)
    margins = {LOOP_NAMES[x.loop]: x.margin for x in r.reports}
    expected = {"starmac": {"angular_momentum": 0.271, "attitude": 0.512, "velocity": 0.0499,
                            "position": 1.200},
                "hummingbird": {"angular_momentum": 0.564, "attitude": 0.0228, "velocity": 0.0809,
                                "position": 0.383}}[airframe]
    assert margins == pytest.approx(expected, abs=0.02)


def test_with_exact_sensors_the_estimator_reproduces_the_ground_truth_table_ii(flights):
    """What moves the loops is the sensors, not the run-up (alignment, take-off) or the filter:
    with exact sensors (noise 1e-9, so the IMU is not taken for stuck on the ground; no GPS
    delay) every margin is within 0.03 of the ground truth's."""
    ideal = SensorParams.ideal()
    sensors = replace(ideal, gyro=replace(ideal.gyro, noise_density_rad_s_rthz=1e-9),
                      accel=replace(ideal.accel, noise_density_m_s2_rthz=1e-9))
    starmac = load_airframe("starmac")
    params = ParamStore(starmac)
    params.set("EKF2_HGT_REF", 0)
    params.set("EKF2_GPS_DELAY", 0.0)
    r = flights("starmac", sensors=sensors, params=params)
    truth = flights("starmac", "ground-truth")
    assert [x.status for x in r.reports] == [x.status for x in truth.reports]
    for x, y in zip(r.reports, truth.reports):
        assert x.margin == pytest.approx(y.margin, abs=0.03), x.loop
    assert r.estimation_errors()["position_m"]["max"] < 0.05


def test_gnss_as_the_height_reference_puts_the_low_paper_flight_on_the_ground(flights):
    """Why the verification makes the barometer the height reference (ESTIMATOR_PARAMS): with
    PX4's default EKF2_HGT_REF = 1 the height follows the receiver's vertical wander (sigma
    4.2 m) and, for seed 2, the Hummingbird hovering 1 m up on the estimate touches down."""
    hummingbird = load_airframe("hummingbird")
    params = ParamStore(hummingbird)              # EKF2_HGT_REF = 1, PX4's default
    r = run_verification(hummingbird, PAPER, seed=2, state_source=ESTIMATOR, params=params)
    baro = run_verification(hummingbird, PAPER, seed=2, state_source=ESTIMATOR)
    assert r.estimation.landed_s > 1.0 and baro.estimation.landed_s == 0.0
    assert r.estimation_errors()["position_m"]["vertical_max"] > 1.0
    assert baro.estimation_errors()["position_m"]["vertical_max"] < 0.5


def test_bad_estimator_inputs_are_refused_with_the_reason():
    starmac = load_airframe("starmac")
    with pytest.raises(ValueError, match="unknown state source 'ekf'"):
        run_verification(starmac, PAPER, state_source="ekf")
    with pytest.raises(ValueError, match="noise acts on the measured state"):
        run_verification(starmac, PAPER, state_source=ESTIMATOR, effects=frozenset({"noise"}))
    with pytest.raises(ValueError, match="unknown sensor 'lidar'"):
        run_verification(starmac, PAPER, state_source=ESTIMATOR,
                         sensor_failures=[SensorFailure("lidar", FAILURE_OFF, 1.0, 2.0)])
    with pytest.raises(ValueError, match="need state_source='estimator'"):
        run_verification(starmac, PAPER, sensor_failures=[SensorFailure("gps", FAILURE_OFF, 1.0, 2.0)])


def test_an_estimator_that_never_aligns_stops_the_flight_before_take_off_with_the_reason():
    """Three satellites: no 3D fix, GNSS never fused, the estimator never ready; the flight
    does not take off (ALIGN_TIMEOUT_S of simulated time on the ground) and says why."""
    from verification.run import ALIGN_TIMEOUT_S, VerificationError
    p = SensorParams()
    poor = replace(p, gps=replace(p.gps, satellites_used=3))
    with pytest.raises(VerificationError, match=rf"not ready after {ALIGN_TIMEOUT_S:g} s on the ground: "
                                                r"estimator: GPS not fused: no 3D fix \(fix type 0\)"):
        run_verification(load_airframe("hummingbird"), PAPER, state_source=ESTIMATOR, sensors=poor)


def test_the_estimator_flight_is_deterministic_for_a_seed(tmp_path):
    csv = tmp_path / "flight.csv"
    csv.write_text("t,north,east,down,yaw\n0,0,0,-1,0\n1,1,0,-1,20\n6,1,0,-1,20\n")
    flight, starmac = load_flight(csv), load_airframe("starmac")
    a, b, other = (run_verification(starmac, flight, seed=s, state_source=ESTIMATOR) for s in (4, 4, 5))
    assert np.array_equal(a.trace.zeta_ned_m, b.trace.zeta_ned_m)
    assert np.array_equal(a.estimation.zeta_hat_ned_m, b.estimation.zeta_hat_ned_m)
    assert [x.a for x in a.reports] == [x.a for x in b.reports]
    assert not np.array_equal(a.estimation.zeta_hat_ned_m, other.estimation.zeta_hat_ned_m)
