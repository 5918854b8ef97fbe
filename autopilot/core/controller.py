"""The FlightController: the nested PD architecture of Fig. 1, one step per Ts.

``step`` chains the blocks in the order of docs/control-law.md's table. The
blocks work on tuples of Python floats (on 3-vectors numpy's fixed cost per
operation is many times the arithmetic); the state's arrays are read once, and
the arrays of :class:`ControlOutput` are built once, at the end.
"""

from __future__ import annotations

import math

import numpy as np

from .attitude import angular_momentum_torque, attitude_error, attitude_torque
from .conditioning import SetpointConditioner
from .config import ControllerConfig
from .inertial import collective_thrust, force_to_attitude, position_to_velocity, velocity_to_force
from .lead import make_lead
from .limits import sigma, sigma_c, wrap_pi
from .messages import (AltitudeSetpoint, AttitudeSetpoint, ControlOutput, LoopSignals,
                       PositionRateSetpoint, PositionSetpoint, RateSetpoint, Vector, VehicleState,
                       VelocitySetpoint, floats)
from .mixer import Mixer
from .stability import ALL_LOOPS, Loop

Setpoint = (PositionSetpoint | PositionRateSetpoint | VelocitySetpoint | AltitudeSetpoint
            | AttitudeSetpoint | RateSetpoint)


class FlightController:
    """Setpoint conditioning -> inertial loop -> eq. 16 + sigma_c -> attitude loop
    -> mixer -> lead compensator -> sigma, at the sample time ``config.Ts_s``.

    ``step`` takes the measured state and a setpoint (position, position rate,
    velocity, altitude, attitude or body rates) and returns the rotor thrust
    commands with every intermediate signal, including the x and y of each loop
    for the sector monitor and which loops ran. ``configure``
    swaps the constants (a gain change) from the next step on, keeping the
    filters' states.
    """

    def __init__(self, config: ControllerConfig, zeta0_ned_m=(0.0, 0.0, 0.0), psi0_rad: float = 0.0):
        self.config = config
        self.conditioner = _conditioner(config, zeta0_ned_m, psi0_rad)
        self.lead = make_lead(config.tau_s, config.lead_T_s, config.Ts_s, config.lead_enabled)
        self.mixer = Mixer(config.delta_m, config.Kt_m)
        self._constants(config)
        self._psi_prev = self._psi_continuous = psi0_rad

    @property
    def gains(self) -> dict[Loop, float]:
        c = self.config
        return {Loop.ANGULAR_MOMENTUM: c.k_yw, Loop.ATTITUDE: c.k_eta,
                Loop.VELOCITY: c.k_vI, Loop.POSITION: c.k_zeta}

    def reset(self, state: VehicleState, rotor_thrust_N: float = 0.0) -> None:
        """Start from this state: the conditioned setpoint at rest on the vehicle's
        pose, the lead compensator in steady state at ``rotor_thrust_N``."""
        psi = float(state.eta_rad[2])
        self.conditioner.reset(state.zeta_ned_m, psi)
        self.lead.reset(rotor_thrust_N)
        self._psi_prev = self._psi_continuous = psi

    def configure(self, config: ControllerConfig) -> None:
        """Use new constants from the next step on.

        Blocks whose constants did not change keep their state; a rebuilt
        setpoint filter restarts at rest on its current value, a rebuilt lead
        compensator in steady state at its current output.
        """
        old, self.config = self.config, config
        if _conditioning_key(old) != _conditioning_key(config):
            self.conditioner = _conditioner(config, self.conditioner.zeta_d_ned_m,
                                            self.conditioner.yaw_filter.value)
        self.conditioner.rate_limiter.set_speed(config.v_max_m_s)
        if _lead_key(old) != _lead_key(config):
            output = self.lead.output
            self.lead = make_lead(config.tau_s, config.lead_T_s, config.Ts_s, config.lead_enabled)
            self.lead.reset(output)
        self.mixer = Mixer(config.delta_m, config.Kt_m)
        self._constants(config)

    def _constants(self, config: ControllerConfig) -> None:
        """Floats the step uses that are derived from the configuration."""
        self._I_b_floats = tuple(float(i) for i in config.I_b_kg_m2)
        self._hover_thrust_N = config.hover_thrust_N

    def step(self, state: VehicleState, setpoint: Setpoint,
             speed_limit_m_s: float | None = None) -> ControlOutput:
        """One control step. ``speed_limit_m_s`` is the rate limiter's speed for this step
        (a navigator's cruise speed); None: the configured ``v_max_m_s``.

        The setpoint's type says which loops run (docs/control-law.md): a position (or
        position-rate) setpoint all four, a velocity setpoint all but the position loop,
        an altitude setpoint the vertical velocity loop and the attitude loop, an attitude
        setpoint the attitude loop, a rate setpoint the angular momentum loop alone.
        ``ControlOutput.closed_loops`` names them.
        """
        c = self.config
        zeta, v_I = floats(state.zeta_ned_m), floats(state.v_I_ned_m_s)
        eta, w = floats(state.eta_rad), floats(state.w_frd_rad_s)
        I_x, I_y, I_z = self._I_b_floats
        y_w = (I_x * w[0], I_y * w[1], I_z * w[2])
        kind = type(setpoint)
        if kind is AttitudeSetpoint or kind is RateSetpoint or kind is AltitudeSetpoint:
            self.conditioner.hold_position(zeta)        # bumpless back to a position setpoint
            zeta_d, x_zeta = zeta, _ZERO3              # the position loop does not run
            if kind is AltitudeSetpoint:
                v_d = (v_I[0], v_I[1], _clamp(float(setpoint.v_d_down_m_s), c.v_max_m_s))
                x_vI, f_Ic = velocity_to_force(v_d, v_I, c.k_vI, c.m_kg, c.g_m_s2)   # x, y: zero
                T_c = collective_thrust(f_Ic[2], eta[0], eta[1], c.tilt_max_rad)
                eta_set, tilt_limited, x_eta, Gamma_c = self._attitude_loop(setpoint.eta_s_rad, eta, y_w)
                closed = _ALTITUDE_LOOPS
            else:
                v_d = x_vI = f_Ic = _ZERO3
                T_c = max(0.0, float(setpoint.T_c_N))
                if kind is AttitudeSetpoint:
                    eta_set, tilt_limited, x_eta, Gamma_c = self._attitude_loop(setpoint.eta_s_rad, eta, y_w)
                    closed = _ATTITUDE_LOOPS
                else:
                    self.conditioner.yaw_filter.reset(eta[2])
                    w_s = floats(setpoint.w_s_frd_rad_s)
                    Gamma_c = angular_momentum_torque((I_x * w_s[0], I_y * w_s[1], I_z * w_s[2]), y_w,
                                                      c.k_yw)
                    eta_set, tilt_limited, x_eta = (eta[0], eta[1], eta[2]), False, _ZERO3
                    closed = _RATE_LOOPS
        else:
            if isinstance(setpoint, VelocitySetpoint):
                self.conditioner.hold_position(zeta)
                zeta_d, x_zeta = zeta, _ZERO3               # the position loop is bypassed
                v_d = _limit_norm(floats(setpoint.v_d_ned_m_s), c.v_max_m_s)
                closed = _VELOCITY_LOOPS
            else:
                v_max = c.v_max_m_s if speed_limit_m_s is None else speed_limit_m_s
                if kind is PositionRateSetpoint:
                    zeta_d = self.conditioner.update_rate(floats(setpoint.zeta_s_dot_ned_m_s), v_max)
                else:
                    zeta_d = self.conditioner.update_position(floats(setpoint.zeta_s_ned_m), v_max)
                v_d = x_zeta = position_to_velocity(zeta_d, zeta, c.k_zeta)
                closed = ALL_LOOPS
            psi_d = self.conditioner.update_yaw(setpoint.psi_s_rad)
            x_vI, f_Ic = velocity_to_force(v_d, v_I, c.k_vI, c.m_kg, c.g_m_s2)
            phi_set, theta_set, T_c, tilt_limited = force_to_attitude(
                f_Ic, eta, c.tilt_max_rad, self._hover_thrust_N)
            eta_set = (phi_set, theta_set, psi_d)
            x_eta, Gamma_c = attitude_torque(attitude_error(eta_set, eta), y_w, c.k_yw, c.k_eta)

        thrust, saturated = sigma(self.lead.update(self.mixer.mix(Gamma_c, T_c)), c.Tmax_N)

        psi = eta[2]
        self._psi_continuous += wrap_pi(psi - self._psi_prev)
        self._psi_prev = psi
        signals = LoopSignals(x_yw=Gamma_c, y_yw=y_w, x_eta=x_eta,
                              y_eta=(eta[0], eta[1], self._psi_continuous),
                              x_vI=x_vI, y_vI=v_I, x_zeta=x_zeta, y_zeta=zeta)
        return ControlOutput(
            thrust_cmd_N=np.array(thrust), saturated=saturated, zeta_d_ned_m=np.array(zeta_d),
            psi_d_rad=eta_set[2], v_d_ned_m_s=np.array(v_d), f_Ic_ned_N=np.array(f_Ic),
            eta_set_rad=np.array(eta_set), tilt_limited=tilt_limited, T_c_N=T_c,
            Gamma_c_frd_Nm=np.array(Gamma_c), signals=signals, closed_loops=closed,
        )

    def _attitude_loop(self, eta_s_rad: Vector, eta: Vector, y_w: Vector):
        """Roll and pitch setpoints through sigma_c, yaw through the yaw filter, then the
        attitude loop: (eta_set, tilt_limited, x_eta, Gamma_c)."""
        c = self.config
        phi_s, theta_s, psi_s = floats(eta_s_rad)
        phi_set, theta_set = sigma_c(phi_s, c.tilt_max_rad), sigma_c(theta_s, c.tilt_max_rad)
        eta_set = (phi_set, theta_set, self.conditioner.update_yaw(psi_s))
        x_eta, Gamma_c = attitude_torque(attitude_error(eta_set, eta), y_w, c.k_yw, c.k_eta)
        return eta_set, (phi_set != phi_s or theta_set != theta_s), x_eta, Gamma_c


_ZERO3 = (0.0, 0.0, 0.0)
_VELOCITY_LOOPS = frozenset({Loop.ANGULAR_MOMENTUM, Loop.ATTITUDE, Loop.VELOCITY})
_ALTITUDE_LOOPS = _VELOCITY_LOOPS                   # the velocity loop on its down axis
_ATTITUDE_LOOPS = frozenset({Loop.ANGULAR_MOMENTUM, Loop.ATTITUDE})
_RATE_LOOPS = frozenset({Loop.ANGULAR_MOMENTUM})


def _conditioning_key(c: ControllerConfig) -> tuple[float, ...]:
    return (c.w_f_rad_s, c.w_f_yaw_rad_s, c.Ts_s)


def _lead_key(c: ControllerConfig) -> tuple:
    return (c.tau_s, c.lead_T_s, c.Ts_s, c.lead_enabled)


def _conditioner(c: ControllerConfig, zeta0: Vector, psi0: float) -> SetpointConditioner:
    return SetpointConditioner(c.v_max_m_s, c.w_f_rad_s, c.w_f_yaw_rad_s, c.Ts_s, zeta0, psi0)


def _clamp(value: float, limit: float) -> float:
    return -limit if value < -limit else (limit if value > limit else value)


def _limit_norm(v: Vector, limit: float) -> Vector:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return v if n <= limit else (v[0] * (limit / n), v[1] * (limit / n), v[2] * (limit / n))
