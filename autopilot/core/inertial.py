"""The inertial loop (Fig. 6) and the force-to-attitude map (eq. 16 as corrected)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .limits import sigma_c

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
    f_x, f_y, f_z = float(f_Ic_ned_N[0]), float(f_Ic_ned_N[1]), float(f_Ic_ned_N[2])
    f_z_att = min(f_z, -0.1 * hover_thrust_N)
    phi, theta, psi = float(eta_rad[0]), float(eta_rad[1]), float(eta_rad[2])
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    phi_raw = s_psi * f_x / f_z_att - c_psi * f_y / f_z_att
    theta_raw = c_psi * f_x / f_z_att + s_psi * f_y / f_z_att
    phi_set = sigma_c(phi_raw, tilt_max_rad)
    theta_set = sigma_c(theta_raw, tilt_max_rad)
    tilt = max(math.cos(phi) * math.cos(theta), math.cos(tilt_max_rad) ** 2)
    T_c = max(0.0, -f_z / tilt)
    return phi_set, theta_set, T_c, (phi_set != phi_raw or theta_set != theta_raw)
