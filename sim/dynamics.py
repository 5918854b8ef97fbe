"""The free-flight plant: ``derivative(t, x, u, p) -> xdot`` (eqs. 8, 9, 10, 14, 17).

- (8)  ``p_dot = v``, ``m v_dot = m g e_D + R(q) F_rotors + F_drag`` with
       ``F_rotors = [0, 0, -T]`` without aerodynamic effects;
- (9)  ``I_b w_dot = -w x (I_b w) + Gamma`` with ``Gamma`` of eq. (14) (plus the
       flapping and drag moments);
- (10) in quaternion form, ``q_dot = q (x) [0, w] / 2`` (equivalent to
       ``eta_dot = J(eta) w`` of eqs. 10 and 12, without its singularity);
- (17) ``T_i_dot = (sigma(T_c,i) - T_i) / tau``.

The ground is handled by :mod:`sim.ground`; ``t`` is unused (the plant is
time-invariant) but kept for the ``f(t, x, u, p)`` integrator signature.
"""

from __future__ import annotations

from ._jit import kernel, zeros
from .aero import body_drag, rotor_wrench
from .attitude import body_to_ned, ned_to_body
from .params import (P_DELTA, P_DRAG, P_FLAPPING, P_G, P_IXX, P_IYY, P_IZZ, P_KT, P_M, P_TAU,
                     P_TMAX, U_CMD, U_WIND_D, U_WIND_E, U_WIND_N)
from .rotor import thrust_rate, wrench_eq14
from .state import (N_ROTORS, N_X, PD, PE, PN, QW, QX, QY, QZ, T1, VD, VE, VN, WX, WY, WZ)

__all__ = ["derivative", "derivative_into", "specific_force"]


@kernel
def derivative(t, x, u, p):
    """Time derivative of the state vector ``x`` under the inputs ``u`` (airborne)."""
    xdot = zeros(N_X)
    derivative_into(t, x, u, p, xdot)
    return xdot


@kernel
def derivative_into(t, x, u, p, xdot):
    """:func:`derivative`, written into ``xdot`` (no allocation: the integrator's form)."""
    qw, qx, qy, qz = x[QW], x[QX], x[QY], x[QZ]
    wx, wy, wz = x[WX], x[WY], x[WZ]
    n_air, e_air, d_air = x[VN] - u[U_WIND_N], x[VE] - u[U_WIND_E], x[VD] - u[U_WIND_D]
    if p[P_FLAPPING] != 0.0 or p[P_DRAG] != 0.0:
        u_air, v_air, w_air = ned_to_body(qw, qx, qy, qz, n_air, e_air, d_air)
        fx, fy, fz, mx, my, mz = rotor_wrench(x, u_air, v_air, w_air, p)
    else:
        mx, my, mz, T = wrench_eq14(x[T1], x[T1 + 1], x[T1 + 2], x[T1 + 3], p[P_DELTA], p[P_KT])
        fx, fy, fz = 0.0, 0.0, -T
    fn, fe, fd = body_to_ned(qw, qx, qy, qz, fx, fy, fz)
    dn, de, dd = body_drag(n_air, e_air, d_air, p)
    m = p[P_M]
    Ixx, Iyy, Izz = p[P_IXX], p[P_IYY], p[P_IZZ]
    xdot[PN], xdot[PE], xdot[PD] = x[VN], x[VE], x[VD]
    xdot[VN] = (fn + dn) / m
    xdot[VE] = (fe + de) / m
    xdot[VD] = p[P_G] + (fd + dd) / m
    xdot[QW] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    xdot[QX] = 0.5 * (qw * wx + qy * wz - qz * wy)
    xdot[QY] = 0.5 * (qw * wy - qx * wz + qz * wx)
    xdot[QZ] = 0.5 * (qw * wz + qx * wy - qy * wx)
    xdot[WX] = (mx + (Iyy - Izz) * wy * wz) / Ixx
    xdot[WY] = (my + (Izz - Ixx) * wz * wx) / Iyy
    xdot[WZ] = (mz + (Ixx - Iyy) * wx * wy) / Izz
    tau, Tmax = p[P_TAU], p[P_TMAX]
    for i in range(N_ROTORS):
        xdot[T1 + i] = thrust_rate(x[T1 + i], u[U_CMD + i], tau, Tmax)


@kernel
def specific_force(t, x, u, p, landed):
    """What an accelerometer measures, ``R(q)^T (v_dot - g e_D)``, body FRD, m/s^2."""
    if landed:
        an, ae, ad = 0.0, 0.0, 0.0
    else:
        xdot = derivative(t, x, u, p)
        an, ae, ad = xdot[VN], xdot[VE], xdot[VD]
    return ned_to_body(x[QW], x[QX], x[QY], x[QZ], an, ae, ad - p[P_G])
