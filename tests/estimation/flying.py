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
from autopilot.core import FlightController, PositionSetpoint, VehicleState
from autopilot.estimation import Estimate, Estimator, EstimatorConfig
from autopilot.flights import load_flight
from autopilot.params import ParamStore
from sim import Simulator
from sim.measurement import Y_BODY_RATE, Y_EULER, Y_POSITION, Y_VELOCITY
from sim.sensors import SensorParams, Sensors


def truth_state(y) -> VehicleState:
    return VehicleState(zeta_ned_m=np.array(y[Y_POSITION]), v_I_ned_m_s=np.array(y[Y_VELOCITY]),
                        eta_rad=np.array(y[Y_EULER]), w_frd_rad_s=np.array(y[Y_BODY_RATE]))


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
    estimates: list = field(default_factory=list)      # (t_s, Estimate)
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
        """Estimate minus truth: position, velocity (m, m/s), Euler angles (deg, wrapped)."""
        a = self.arrays(after_s, before_s)
        return (a["position"] - a["true_position"], a["velocity"] - a["true_velocity"],
                wrap_deg(np.degrees(a["euler"] - a["true_euler"])))

    def estimate_at(self, t_s: float) -> Estimate:
        return min(self.estimates, key=lambda e: abs(e[0] - t_s))[1]


def fly(airframe: str = "hummingbird", flight: str = "paper", duration_s: float | None = None,
        align_s: float = 12.0, sensor_params: SensorParams = SensorParams(),
        config: EstimatorConfig | None = None, seed: int = 1, estimate_from_s: float | None = None,
        hook: Callable[[float, Sensors, Estimator], None] | None = None, every: int = 10,
        start_ned_m=None) -> Run:
    """Fly ``flight`` (its first ``duration_s`` s) after ``align_s`` s of hover."""
    af = load_airframe(airframe)
    fl = load_flight(flight)
    Ts = af.control.Ts_s
    start = tuple(start_ned_m or fl.start_ned_m)
    sim = Simulator(af, seed=seed, initial_position_ned_m=start, start_hovering=start[2] < 0.0)
    sensors = Sensors(sensor_params, seed=seed, imu_period_s=Ts)
    if config is None:      # the geo lookup PX4 does: the declination at home
        config = EstimatorConfig(mag_decl_deg=sensors.declination_deg)
    est = Estimator(config, initial_height_m=-start[2])
    controller_config = ParamStore(af).controller_config()
    fc = FlightController(controller_config, zeta0_ned_m=start, psi0_rad=fl.start_yaw_rad)
    fc.reset(truth_state(sim.true_signals()[0]),
             rotor_thrust_N=controller_config.hover_thrust_N / 4 if start[2] < 0.0 else 0.0)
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
        out = fc.step(state if on_estimate else truth_state(y), PositionSetpoint(zeta_s, psi_s))
        run.t_s.append(t)
        run.true_position.append(y[0:3])
        run.true_velocity.append(y[3:6])
        run.true_euler.append(y[6:9])
        x = est.x.tolist()
        run.position.append(x[7:10])
        run.velocity.append(x[4:7])
        run.euler.append(state.eta_rad.tolist())
        run.gps_error.append(sensors.gps.position_error_ned_m)
        run.setpoint.append(out.zeta_d_ned_m.tolist())
        if k % every == 0:
            run.estimates.append((t, est.estimate()))
        sim.advance(out.thrust_cmd_N, Ts)
    return run
