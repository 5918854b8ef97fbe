"""Rotors: geometry of eq. (14), the thrust saturation sigma and the rotor lag of eq. (17).

Rotor ``i`` (1-based) sits at ``delta (ARM_X[i-1], ARM_Y[i-1])`` in the body
plane: 1 front (+x), 2 right (+y), 3 back (-x), 4 left (-y). Its reaction torque
about body z is ``YAW_SIGN[i-1] Kt T_i``, which gives
``gamma_z = Kt (-T1 + T2 - T3 + T4)`` as in docs/control-law.md (eq. 14).
"""

from __future__ import annotations

from ._jit import kernel

__all__ = ["ARM_X", "ARM_Y", "YAW_SIGN", "sigma", "thrust_rate", "wrench_eq14"]

ARM_X = (1.0, 0.0, -1.0, 0.0)
ARM_Y = (0.0, 1.0, 0.0, -1.0)
YAW_SIGN = (-1.0, 1.0, -1.0, 1.0)


@kernel
def sigma(T_c, Tmax):
    """The per-rotor saturation sigma: ``T_c`` clamped to ``[0, Tmax]``."""
    return min(max(T_c, 0.0), Tmax)


@kernel
def thrust_rate(T, T_c, tau, Tmax):
    """Eq. (17), ``T = sigma(T_c) / (tau s + 1)``: returns ``dT/dt``."""
    return (sigma(T_c, Tmax) - T) / tau


@kernel
def wrench_eq14(T1, T2, T3, T4, delta, Kt):
    """Eq. (14): body torques and total thrust ``(gamma_x, gamma_y, gamma_z, T)``."""
    return (delta * (T4 - T2), delta * (T1 - T3), Kt * (-T1 + T2 - T3 + T4),
            T1 + T2 + T3 + T4)
