"""The attitude loop (Fig. 4) on the Euler angles and the scaled rates y_w = I_b w."""

from __future__ import annotations

import numpy as np

from .limits import wrap_pi


def attitude_error(eta_set_rad: np.ndarray, eta_rad: np.ndarray) -> np.ndarray:
    """e_eta = eta_set - eta, the yaw error wrapped to [-pi, pi)."""
    e_eta = eta_set_rad - eta_rad
    e_eta[2] = wrap_pi(float(e_eta[2]))
    return e_eta


def attitude_torque(e_eta_rad: np.ndarray, y_w: np.ndarray, k_yw: float,
                    k_eta: float) -> tuple[np.ndarray, np.ndarray]:
    """x_eta = k_eta e_eta; Gamma_c = k_yw (x_eta - y_w). Returns (x_eta, Gamma_c)."""
    x_eta = k_eta * e_eta_rad
    return x_eta, k_yw * (x_eta - y_w)


def attitude_error_xyz(eta_set_rad, eta_rad) -> tuple[float, float, float]:
    """:func:`attitude_error` on 3-sequences of floats (the controller's hot path)."""
    return (eta_set_rad[0] - eta_rad[0], eta_set_rad[1] - eta_rad[1],
            wrap_pi(eta_set_rad[2] - eta_rad[2]))


def attitude_torque_xyz(e_eta_rad, y_w, k_yw: float, k_eta: float):
    """:func:`attitude_torque` on 3-sequences of floats, returning tuples."""
    x_eta = (k_eta * e_eta_rad[0], k_eta * e_eta_rad[1], k_eta * e_eta_rad[2])
    return x_eta, (k_yw * (x_eta[0] - y_w[0]), k_yw * (x_eta[1] - y_w[1]),
                   k_yw * (x_eta[2] - y_w[2]))
