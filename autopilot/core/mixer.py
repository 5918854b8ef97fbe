"""The mixer: the inverse of eq. 14 ('+' frame: rotor 1 front, 2 right, 3 back, 4 left)."""

from __future__ import annotations

import numpy as np

from .messages import Vector


def allocation_matrix(delta_m: float, Kt_m: float) -> np.ndarray:
    """Eq. 14: [gamma_x, gamma_y, gamma_z, T] = M @ [T1, T2, T3, T4] (the plant's side;
    the mixer inverts it)."""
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
        # The closed form of inv(allocation_matrix), rows T1..T4 (docs/control-law.md):
        # T1 = T/4 + gy/(2 d) - gz/(4 Kt), T2 = T/4 - gx/(2 d) + gz/(4 Kt), ...
        self.inverse = (
            (0.0, 1.0 / (2 * d), -1.0 / (4 * k), 0.25),
            (-1.0 / (2 * d), 0.0, 1.0 / (4 * k), 0.25),
            (0.0, -1.0 / (2 * d), -1.0 / (4 * k), 0.25),
            (1.0 / (2 * d), 0.0, 1.0 / (4 * k), 0.25),
        )

    def mix(self, Gamma_c_frd_Nm: Vector, T_c_N: float) -> list[float]:
        """Rotor thrust commands T_c,i (unsaturated) for a torque and a collective thrust:
        ``inverse @ [gamma_x, gamma_y, gamma_z, T]``, unrolled. Every row keeps its zero
        entry, so a non-finite torque component reaches every rotor."""
        gx, gy, gz = Gamma_c_frd_Nm
        (m00, m01, m02, _), (m10, m11, m12, _), (m20, m21, m22, _), (m30, m31, m32, _) = self.inverse
        t = 0.25 * T_c_N
        return [m00 * gx + m01 * gy + m02 * gz + t, m10 * gx + m11 * gy + m12 * gz + t,
                m20 * gx + m21 * gy + m22 * gz + t, m30 * gx + m31 * gy + m32 * gz + t]
