"""Fly autopilot.core against sim in one process with the sensor models feeding the estimator.

Like ``gcs_tools/verify/run.py``: the simulator's truth goes through ``sim.sensors`` into
``autopilot.estimation``, which runs alongside the controller; the controller flies on the
truth, or on the estimate from ``estimate_from_s`` on (closed loop). The vehicle starts
hovering at the flight's start point; the flight's setpoints begin ``align_s`` later.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from airframes import load_airframe
from autopilot.core import FlightController, PositionSetpoint
from autopilot.estimation import Estimator, EstimatorConfig, EstimatorStatus
from autopilot.flights import load_flight, start_at_hover
from autopilot.params import ParamStore
from sim import Simulator
from sim.sensors import SensorParams, Sensors
from verification.run import vehicle_state


def wrap_deg(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


@dataclass
class Run:
    """Per-step series (time, truth, estimate) and a full estimate every ``every`` steps."""

    t_s: list = field(default_factory=list)
    true_position: list = field(default_factory=list)
    true_velocity: list = field(default_factory=list)
    true_euler: list = field(default_factory=list)
    position: list = field(default_factory=list)
    velocity: list = field(default_factory=list)
    euler: list = field(default_factory=list)
    gps_error: list = field(default_factory=list)      # the receiver's own position error
    setpoint: list = field(default_factory=list)
    statuses: list = field(default_factory=list)      # (t_s, EstimatorStatus)
    estimator: Estimator | None = None
    sensors: Sensors | None = None
    align_s: float = 0.0

    def arrays(self, after_s: float = -math.inf, before_s: float = math.inf):
        """The series as arrays over ``after_s <= t < before_s``."""
        t = np.array(self.t_s)
        keep = (t >= after_s) & (t < before_s)
        return {name: np.array(getattr(self, name))[keep] for name in
                ("t_s", "true_position", "true_velocity", "true_euler", "position", "velocity",
                 "euler", "gps_error", "setpoint")}

    def errors(self, after_s: float = -math.inf, before_s: float = math.inf):
        """EstimatorStatus minus truth: position, velocity (m, m/s), Euler angles (deg, wrapped)."""
        a = self.arrays(after_s, before_s)
        return (a["position"] - a["true_position"], a["velocity"] - a["true_velocity"],
                wrap_deg(np.degrees(a["euler"] - a["true_euler"])))

    def status_at(self, t_s: float) -> EstimatorStatus:
        return min(self.statuses, key=lambda e: abs(e[0] - t_s))[1]


def fly(airframe: str = "hummingbird", flight: str = "paper", duration_s: float | None = None,
        align_s: float = 12.0, sensor_params: SensorParams = SensorParams(),
        config: EstimatorConfig | None = None, seed: int = 1, estimate_from_s: float | None = None,
        hook: Callable[[float, Sensors, Estimator], None] | None = None, every: int = 10) -> Run:
    """Fly ``flight`` (its first ``duration_s`` s) after ``align_s`` s of hover at its start."""
    af = load_airframe(airframe)
    fl = load_flight(flight)
    Ts = af.control.Ts_s
    start = tuple(fl.start_ned_m)
    sim = Simulator(af, seed=seed, initial_position_ned_m=start, initial_yaw_rad=fl.start_yaw_rad,
                    start_hovering=True)
    sensors = Sensors(sensor_params, seed=seed, imu_period_s=Ts)
    if config is None:      # the geo lookup PX4 does: the declination at home
        config = EstimatorConfig(mag_decl_deg=sensors.declination_deg)
    est = Estimator(config, initial_height_m=-start[2])
    params = ParamStore(af)
    fc = FlightController(params.controller_config(), zeta0_ned_m=start, psi0_rad=fl.start_yaw_rad)
    start_at_hover(fc, params.stability_monitor(), vehicle_state(sim.true_signals()[0]))
    run = Run(estimator=est, sensors=sensors, align_s=align_s)
    steps = round((align_s + (fl.duration_s if duration_s is None else duration_s)) / Ts)
    for k in range(steps):
        t = sim.time_s
        y = sim.true_signals()[0]
        if hook is not None:
            hook(t, sensors, est)
        r = sensors.sample(t, y)
        state = est.step(t, r.gyro_frd_rad_s, r.accel_frd_m_s2, r.mag_frd_gauss,
                         None if r.baro is None else r.baro.pressure_alt_m, r.gps)
        zeta_s, psi_s = fl.setpoint(t - align_s) if t >= align_s else (np.array(start), 0.0)
        on_estimate = estimate_from_s is not None and t >= estimate_from_s
        out = fc.step(state if on_estimate else vehicle_state(y), PositionSetpoint(zeta_s, psi_s))
        run.t_s.append(t)
        run.true_position.append(y[0:3])
        run.true_velocity.append(y[3:6])
        run.true_euler.append(y[6:9])
        x = est.x.tolist()
        run.position.append(x[7:10])
        run.velocity.append(x[4:7])
        run.euler.append(list(state.eta_rad))
        run.gps_error.append(sensors.gps.position_error_ned_m)
        run.setpoint.append(out.zeta_d_ned_m.tolist())
        if k % every == 0:
            run.statuses.append((t, est.status()))
        sim.advance(out.thrust_cmd_N, Ts)
    return run
