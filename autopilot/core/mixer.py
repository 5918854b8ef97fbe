"""The mixer: the inverse of eq. 14 ('+' frame: rotor 1 front, 2 right, 3 back, 4 left)."""

from __future__ import annotations

import numpy as np


def allocation_matrix(delta_m: float, Kt_m: float) -> np.ndarray:
    """Eq. 14: [gamma_x, gamma_y, gamma_z, T] = M @ [T1, T2, T3, T4]."""
    d, k = delta_m, Kt_m
    return np.array([
        [0.0, -d, 0.0, d],
        [d, 0.0, -d, 0.0],
        [-k, k, -k, k],
        [1.0, 1.0, 1.0, 1.0],
    ])


class Mixer:
    """Body torque and collective thrust to the four rotor thrusts."""

    def __init__(self, delta_m: float, Kt_m: float):
        if delta_m * Kt_m == 0.0:
            raise ValueError("delta * Kt = 0: eq. 14 is not invertible")
        d, k = delta_m, Kt_m
        # The closed form of inv(allocation_matrix), as in NOTES.md.
        self.inverse = np.array([
            [0.0, 1.0 / (2 * d), -1.0 / (4 * k), 0.25],
            [-1.0 / (2 * d), 0.0, 1.0 / (4 * k), 0.25],
            [0.0, -1.0 / (2 * d), -1.0 / (4 * k), 0.25],
            [1.0 / (2 * d), 0.0, 1.0 / (4 * k), 0.25],
        ])

    def mix(self, Gamma_c_frd_Nm: np.ndarray, T_c_N: float) -> np.ndarray:
        """Rotor thrust commands T_c,i (unsaturated) for a torque and a collective thrust."""
        return self.inverse[:, :3] @ Gamma_c_frd_Nm + 0.25 * T_c_N
