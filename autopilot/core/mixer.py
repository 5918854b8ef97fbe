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
        self._rows = tuple(self.inverse[:, :3].ravel().tolist())

    def mix(self, Gamma_c_frd_Nm: np.ndarray, T_c_N: float) -> np.ndarray:
        """Rotor thrust commands T_c,i (unsaturated) for a torque and a collective thrust."""
        return self.inverse[:, :3] @ Gamma_c_frd_Nm + 0.25 * T_c_N

    def mix_floats(self, gx: float, gy: float, gz: float, T_c_N: float) -> list[float]:
        """:meth:`mix` on floats, for the controller's hot path (a 4x3 product is
        cheaper in Python than through numpy, and unrolled). Every row keeps its zero entry, so
        a non-finite torque component reaches every rotor exactly as in ``mix``."""
        m00, m01, m02, m10, m11, m12, m20, m21, m22, m30, m31, m32 = self._rows
        t = 0.25 * T_c_N
        return [m00 * gx + m01 * gy + m02 * gz + t, m10 * gx + m11 * gy + m12 * gz + t,
                m20 * gx + m21 * gy + m22 * gz + t, m30 * gx + m31 * gy + m32 * gz + t]
