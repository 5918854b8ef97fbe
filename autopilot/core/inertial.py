"""The inertial loop (Fig. 6) and the force-to-attitude map (eq. 16 as corrected)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


E_D = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, slots=True)
class InertialOutput:
    e_zeta_ned_m: np.ndarray
    v_d_ned_m_s: np.ndarray
    e_v_ned_m_s: np.ndarray
    f_Ic_ned_N: np.ndarray


def position_to_velocity(zeta_d_ned_m: np.ndarray, zeta_ned_m: np.ndarray,
                         k_zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """e_zeta = zeta_d - zeta; v_d = k_zeta e_zeta."""
    e_zeta = zeta_d_ned_m - zeta_ned_m
    return e_zeta, k_zeta * e_zeta


def velocity_to_force(v_d_ned_m_s: np.ndarray, v_I_ned_m_s: np.ndarray, k_vI: float,
                      m_kg: float, g_m_s2: float) -> tuple[np.ndarray, np.ndarray]:
    """e_v = v_d - v_I; f_Ic = k_vI e_v - m g e_D (gravity compensation)."""
    e_v = v_d_ned_m_s - v_I_ned_m_s
    return e_v, k_vI * e_v - (m_kg * g_m_s2) * E_D


def position_to_velocity_xyz(zeta_d_ned_m, zeta_ned_m, k_zeta: float):
    """:func:`position_to_velocity` on 3-sequences of floats, returning tuples (the
    controller's hot path: cheaper than numpy on 3-vectors, same numbers)."""
    e_zeta = (zeta_d_ned_m[0] - zeta_ned_m[0], zeta_d_ned_m[1] - zeta_ned_m[1],
              zeta_d_ned_m[2] - zeta_ned_m[2])
    return e_zeta, (k_zeta * e_zeta[0], k_zeta * e_zeta[1], k_zeta * e_zeta[2])


def velocity_to_force_xyz(v_d_ned_m_s, v_I_ned_m_s, k_vI: float, m_kg: float, g_m_s2: float):
    """:func:`velocity_to_force` on 3-sequences of floats, returning tuples.

    Only the down component carries the gravity term; ``x - 0.0 == x`` for every
    float, so the north and east components equal the array form's."""
    e_v = (v_d_ned_m_s[0] - v_I_ned_m_s[0], v_d_ned_m_s[1] - v_I_ned_m_s[1],
           v_d_ned_m_s[2] - v_I_ned_m_s[2])
    return e_v, (k_vI * e_v[0], k_vI * e_v[1], k_vI * e_v[2] - m_kg * g_m_s2)


def force_to_attitude(f_Ic_ned_N: np.ndarray, eta_rad: np.ndarray, tilt_max_rad: float,
                      hover_thrust_N: float) -> tuple[float, float, float, bool]:
    """Eq. 16 as corrected in NOTES.md, sigma_c, and the collective thrust.

    phi_set = s_psi f_x/f_z - c_psi f_y/f_z and theta_set = c_psi f_x/f_z + s_psi f_y/f_z,
    then both clamped to +-tilt_max (sigma_c). ``f_z`` is kept at or below
    -0.1 m g so the ratios stay finite even if the demand points downward.

    Collective thrust: T_c = -f_Ic,z / (cos phi cos theta) with the measured roll
    and pitch, so that the vertical component of the thrust the vehicle actually
    produces equals the demand; the cosine product is floored at cos^2(tilt_max)
    and T_c at 0. Returns (phi_set, theta_set, T_c, tilt_limited).
    """
    return force_to_attitude_xyz(float(f_Ic_ned_N[0]), float(f_Ic_ned_N[1]), float(f_Ic_ned_N[2]),
                                 float(eta_rad[0]), float(eta_rad[1]), float(eta_rad[2]),
                                 tilt_max_rad, hover_thrust_N)


def force_to_attitude_xyz(f_x: float, f_y: float, f_z: float, phi: float, theta: float, psi: float,
                          tilt_max_rad: float, hover_thrust_N: float):
    """:func:`force_to_attitude` on floats (the controller's hot path).

    The clamps are comparisons rather than ``min``/``max`` calls (cheaper), written
    so that a NaN passes through as it does through ``min``/``max`` with the
    value first: both comparisons are false for NaN. The floor of ``T_c`` at 0 is
    ``max(0, x)``, which gives 0 for NaN, and is kept as such.
    """
    f_z_cap = -0.1 * hover_thrust_N
    f_z_att = f_z_cap if f_z_cap < f_z else f_z                          # min(f_z, -0.1 m g)
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    phi_raw = s_psi * f_x / f_z_att - c_psi * f_y / f_z_att
    theta_raw = c_psi * f_x / f_z_att + s_psi * f_y / f_z_att
    lim = tilt_max_rad                                                   # sigma_c
    phi_set = -lim if phi_raw < -lim else (lim if phi_raw > lim else phi_raw)
    theta_set = -lim if theta_raw < -lim else (lim if theta_raw > lim else theta_raw)
    tilt = math.cos(phi) * math.cos(theta)
    tilt_floor = math.cos(tilt_max_rad) ** 2
    tilt = tilt_floor if tilt < tilt_floor else tilt
    T_c = max(0.0, -f_z / tilt)
    return phi_set, theta_set, T_c, (phi_set != phi_raw or theta_set != theta_raw)
