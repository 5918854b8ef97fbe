"""The inertial loop (Fig. 6) and the force-to-attitude map (eq. 16 as corrected).

Vectors are NED 3-sequences of floats; results are tuples (docs/control-law.md).
"""

from __future__ import annotations

import math

from .limits import sigma_c
from .messages import Vector, Vector3


def position_to_velocity(zeta_d_ned_m: Vector, zeta_ned_m: Vector, k_zeta: float) -> Vector3:
    """v_d = k_zeta e_zeta with e_zeta = zeta_d - zeta. v_d is also the position loop's
    plant input x_zeta."""
    return (k_zeta * (zeta_d_ned_m[0] - zeta_ned_m[0]), k_zeta * (zeta_d_ned_m[1] - zeta_ned_m[1]),
            k_zeta * (zeta_d_ned_m[2] - zeta_ned_m[2]))


def velocity_to_force(v_d_ned_m_s: Vector, v_I_ned_m_s: Vector, k_vI: float, m_kg: float,
                      g_m_s2: float) -> tuple[Vector3, Vector3]:
    """x_vI = k_vI e_v with e_v = v_d - v_I, and f_Ic = x_vI - m g e_D (gravity
    compensation, on the down component only). Returns (x_vI, f_Ic)."""
    x_vI = (k_vI * (v_d_ned_m_s[0] - v_I_ned_m_s[0]), k_vI * (v_d_ned_m_s[1] - v_I_ned_m_s[1]),
            k_vI * (v_d_ned_m_s[2] - v_I_ned_m_s[2]))
    return x_vI, (x_vI[0], x_vI[1], x_vI[2] - m_kg * g_m_s2)


def force_to_attitude(f_Ic_ned_N: Vector, eta_rad: Vector, tilt_max_rad: float,
                      hover_thrust_N: float) -> tuple[float, float, float, bool]:
    """Eq. 16 as corrected (docs/control-law.md), sigma_c, and the collective thrust.

    phi_set = s_psi f_x/f_z - c_psi f_y/f_z and theta_set = c_psi f_x/f_z + s_psi f_y/f_z,
    then both clamped to +-tilt_max (sigma_c). ``f_z`` is kept at or below
    -0.1 m g so the ratios stay finite even if the demand points downward.

    Collective thrust: T_c = -f_Ic,z / (cos phi cos theta) with the measured roll
    and pitch, so that the vertical component of the thrust the vehicle actually
    produces equals the demand; the cosine product is floored at cos^2(tilt_max)
    and T_c at 0 (``max``, which gives 0 for a NaN demand). Returns
    (phi_set, theta_set, T_c, tilt_limited).
    """
    f_x, f_y, f_z = f_Ic_ned_N
    phi, theta, psi = eta_rad
    f_z_cap = -0.1 * hover_thrust_N
    f_z_att = f_z_cap if f_z_cap < f_z else f_z                         # min(f_z, -0.1 m g)
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    phi_raw = s_psi * f_x / f_z_att - c_psi * f_y / f_z_att
    theta_raw = c_psi * f_x / f_z_att + s_psi * f_y / f_z_att
    phi_set, theta_set = sigma_c(phi_raw, tilt_max_rad), sigma_c(theta_raw, tilt_max_rad)
    T_c = collective_thrust(f_z, phi, theta, tilt_max_rad)
    return phi_set, theta_set, T_c, (phi_set != phi_raw or theta_set != theta_raw)


def collective_thrust(f_z_N: float, phi_rad: float, theta_rad: float, tilt_max_rad: float) -> float:
    """T_c = -f_Ic,z / (cos phi cos theta) with the measured roll and pitch, the cosine
    product floored at cos^2(tilt_max) and T_c at 0 (``max``: 0 for a NaN demand)."""
    tilt = math.cos(phi_rad) * math.cos(theta_rad)
    tilt_floor = math.cos(tilt_max_rad) ** 2
    tilt = tilt_floor if tilt < tilt_floor else tilt                   # max(tilt, floor)
    return max(0.0, -f_z_N / tilt)
