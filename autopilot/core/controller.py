"""The FlightController: the nested PD architecture of Fig. 1, one step per Ts.

``step`` chains the blocks in the order of docs/control-law.md's table. The
blocks work on tuples of Python floats (on 3-vectors numpy's fixed cost per
operation is many times the arithmetic); the state's arrays are read once, and
the arrays of :class:`ControlOutput` are built once, at the end.
"""

from __future__ import annotations

import math

import numpy as np

from .attitude import attitude_error, attitude_torque
from .conditioning import SetpointConditioner
from .config import ControllerConfig
from .inertial import force_to_attitude, position_to_velocity, velocity_to_force
from .lead import make_lead
from .limits import sigma, wrap_pi
from .messages import (ControlOutput, LoopSignals, PositionSetpoint, Vector, VehicleState,
                       VelocitySetpoint, floats)
from .mixer import Mixer
from .stability import Loop


class FlightController:
    """Setpoint conditioning -> inertial loop -> eq. 16 + sigma_c -> attitude loop
    -> mixer -> lead compensator -> sigma, at the sample time ``config.Ts_s``.

    ``step`` takes the measured state and a position (or velocity) setpoint
    and returns the rotor thrust commands with every intermediate signal,
    including the x and y of each loop for the sector monitor. ``configure``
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

    def step(self, state: VehicleState, setpoint: PositionSetpoint | VelocitySetpoint,
             speed_limit_m_s: float | None = None) -> ControlOutput:
        """One control step. ``speed_limit_m_s`` is the rate limiter's speed for this step
        (a navigator's cruise speed); None: the configured ``v_max_m_s``."""
        c = self.config
        zeta, v_I = floats(state.zeta_ned_m), floats(state.v_I_ned_m_s)
        eta, w = floats(state.eta_rad), floats(state.w_frd_rad_s)
        if isinstance(setpoint, VelocitySetpoint):
            self.conditioner.hold_position(zeta)
            zeta_d, x_zeta = zeta, (0.0, 0.0, 0.0)          # the position loop is bypassed
            v_d = _limit_norm(floats(setpoint.v_d_ned_m_s), c.v_max_m_s)
        else:
            v_max = c.v_max_m_s if speed_limit_m_s is None else speed_limit_m_s
            zeta_d = self.conditioner.update_position(floats(setpoint.zeta_s_ned_m), v_max)
            v_d = x_zeta = position_to_velocity(zeta_d, zeta, c.k_zeta)
        psi_d = self.conditioner.update_yaw(setpoint.psi_s_rad)
        x_vI, f_Ic = velocity_to_force(v_d, v_I, c.k_vI, c.m_kg, c.g_m_s2)

        phi_set, theta_set, T_c, tilt_limited = force_to_attitude(
            f_Ic, eta, c.tilt_max_rad, self._hover_thrust_N)
        eta_set = (phi_set, theta_set, psi_d)
        I_x, I_y, I_z = self._I_b_floats
        y_w = (I_x * w[0], I_y * w[1], I_z * w[2])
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
            psi_d_rad=psi_d, v_d_ned_m_s=np.array(v_d), f_Ic_ned_N=np.array(f_Ic),
            eta_set_rad=np.array(eta_set), tilt_limited=tilt_limited, T_c_N=T_c,
            Gamma_c_frd_Nm=np.array(Gamma_c), signals=signals,
        )


def _conditioning_key(c: ControllerConfig) -> tuple[float, ...]:
    return (c.w_f_rad_s, c.w_f_yaw_rad_s, c.Ts_s)


def _lead_key(c: ControllerConfig) -> tuple:
    return (c.tau_s, c.lead_T_s, c.Ts_s, c.lead_enabled)


def _conditioner(c: ControllerConfig, zeta0: Vector, psi0: float) -> SetpointConditioner:
    return SetpointConditioner(c.v_max_m_s, c.w_f_rad_s, c.w_f_yaw_rad_s, c.Ts_s, zeta0, psi0)


def _limit_norm(v: Vector, limit: float) -> Vector:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return v if n <= limit else (v[0] * (limit / n), v[1] * (limit / n), v[2] * (limit / n))
