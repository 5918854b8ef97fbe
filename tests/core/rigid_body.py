"""A minimal rigid-body quadrotor written for the tests: eqs. 8-12, no rotor lag.

Deliberately independent of ``sim``: Euler angles, J(eta) of eq. 12, RK4.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core import VehicleState


def rotation_body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """R^T of eq. 11 (ZYX)."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    return np.array([
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ])


class RigidBodyPlant:
    """State x = [zeta(3), v_I(3), eta(3), w(3)]; input = the four rotor thrusts."""

    def __init__(self, config, zeta0=(0.0, 0.0, -1.0), psi0=0.0, dt=0.001, g=9.81):
        self.c, self.dt, self.g = config, dt, g
        self.I_b = np.array(config.I_b_kg_m2)
        self.x = np.zeros(12)
        self.x[0:3] = zeta0
        self.x[8] = psi0

    def derivative(self, x: np.ndarray, thrust: np.ndarray) -> np.ndarray:
        c = self.c
        phi, theta, psi = x[6:9]
        w = x[9:12]
        T = float(np.sum(thrust))
        d, k = c.delta_m, c.Kt_m
        Gamma = np.array([d * (thrust[3] - thrust[1]), d * (thrust[0] - thrust[2]),
                          k * (-thrust[0] + thrust[1] - thrust[2] + thrust[3])])
        a = np.array([0.0, 0.0, self.g]) - (T / c.m_kg) * rotation_body_to_ned(phi, theta, psi)[:, 2]
        w_dot = (Gamma - np.cross(w, self.I_b * w)) / self.I_b
        tt, cf, sf = math.tan(theta), math.cos(phi), math.sin(phi)
        J = np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf],
                      [0.0, sf / math.cos(theta), cf / math.cos(theta)]])
        return np.concatenate([x[3:6], a, J @ w, w_dot])

    def advance(self, thrust: np.ndarray, duration: float) -> None:
        thrust = np.clip(np.asarray(thrust, dtype=float), 0.0, self.c.Tmax_N)
        for _ in range(round(duration / self.dt)):
            h, x, f = self.dt, self.x, self.derivative
            k1 = f(x, thrust)
            k2 = f(x + 0.5 * h * k1, thrust)
            k3 = f(x + 0.5 * h * k2, thrust)
            k4 = f(x + h * k3, thrust)
            self.x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)

    def state(self) -> VehicleState:
        x = self.x
        return VehicleState(zeta_ned_m=x[0:3].copy(), v_I_ned_m_s=x[3:6].copy(),
                            eta_rad=x[6:9].copy(), w_frd_rad_s=x[9:12].copy())
