"""The estimate pinned bit for bit, on both of its paths: in process (``run_verification``
with ``state_source="estimator"``: sensors -> ``Estimator.step``) and over MAVLink
(``HilEncoder`` HIL_SENSOR / HIL_GPS, decoded by pymavlink, -> ``EstimatorSource.step``).
A pure speed-up (docs/estimation.md, "Speed") must leave these digests alone."""

from __future__ import annotations

import hashlib
from dataclasses import replace

from airframes import load_airframe
from autopilot.estimation import Estimator
from autopilot.flights import load_flight
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.state_source import EstimatorSource
from mavkit.geo import PX4_SITL_HOME
from sim.hil_messages import HilEncoder
from sim.measurement import Measurement
from sim.sensors import FAILURE_INTERMITTENT, SensorParams, Sensors
from tests.sim.test_sensors_pinned import encode, truth
from verification.run import ESTIMATOR, SensorFailure, run_verification


def sha(out: list[str]) -> str:
    return hashlib.sha256(" ".join(out).encode()).hexdigest()


def flight_digest(airframe: str, failures=()) -> str:
    flight = replace(load_flight("paper"), duration_s=12.0)
    r = run_verification(load_airframe(airframe), flight, seed=0, state_source=ESTIMATOR,
                         sensor_failures=failures)
    e, out = r.estimation, []
    for series in (r.trace.zeta_ned_m, e.zeta_hat_ned_m, e.v_hat_ned_m_s, e.eta_hat_rad):
        encode([[float(c) for c in v] for v in series], out)
    encode((e.align_s, r.sim_time_s, e.gyro_bias_error_rad_s, e.accel_bias_error_m_s2), out)
    s = e.statuses[-1]
    encode((s.reset_counter, int(s.flags), s.vel_test_ratio, s.pos_horiz_test_ratio,
            s.covariance.ravel().tolist()), out)
    return sha(out)


def test_the_in_process_estimate_is_pinned():
    # re-pinned once when the controller's filter and lead coefficients became closed forms
    # (they differ from scipy.signal.cont2discrete's by <= 5e-13 relative; the controller's
    # own pinned trajectory, tests/core/test_pinned_trajectory.py, held at 1e-12)
    assert flight_digest("hummingbird") == "fa1b241da4ab9d4ac290b3b879f35f28f6eb8ccde36e7c22fe9af341b5451adb"
    gps = (SensorFailure("gps", FAILURE_INTERMITTENT, 2.0, 6.0),)
    assert flight_digest("starmac", gps) == "bb6cbc4d274453901ce0f5aa40970fcdf913719eab960b88d3520998f1503a31"


def test_the_estimate_over_mavlink_is_pinned():
    sensors = Sensors(SensorParams(), seed=5, imu_period_s=0.01)
    encoder, parser = HilEncoder(), mav.MAVLink(None)
    source = EstimatorSource(Estimator(), PX4_SITL_HOME)
    out: list[str] = []
    for i in range(1, 2001):
        t_us = i * 10_000
        y = truth(t_us * 1e-6)
        data = encoder.datagram(t_us, Measurement.from_signals(t_us * 1e-6, y, False), (0.0, 0.0, 0.0),
                                sensors.sample(t_us * 1e-6, y))
        msgs = parser.parse_buffer(data) or []
        sensor = next(m for m in msgs if m.get_type() == "HIL_SENSOR")
        gps = next((m for m in msgs if m.get_type() == "HIL_GPS"), None)
        e = source.step(t_us, sensor, gps)
        st = e.state
        encode((st.zeta_ned_m.tolist(), st.v_I_ned_m_s.tolist(), st.eta_rad.tolist(),
                st.w_frd_rad_s.tolist(), tuple(e.valid)), out)
    assert sha(out) == "49f2dcbd5caaaae80faed4e241a393391c21918b7a8bc3463bf3488a371ed19e"
