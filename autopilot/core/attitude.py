"""The attitude loop (Fig. 4) on the Euler angles and the scaled rates y_w = I_b w.

Vectors are 3-sequences of floats; results are tuples (docs/control-law.md).
"""

from __future__ import annotations

from .limits import wrap_pi
from .messages import Vector, Vector3


def attitude_error(eta_set_rad: Vector, eta_rad: Vector) -> Vector3:
    """e_eta = eta_set - eta, the yaw error wrapped to [-pi, pi)."""
    return (eta_set_rad[0] - eta_rad[0], eta_set_rad[1] - eta_rad[1],
            wrap_pi(eta_set_rad[2] - eta_rad[2]))


def attitude_torque(e_eta_rad: Vector, y_w: Vector, k_yw: float,
                    k_eta: float) -> tuple[Vector3, Vector3]:
    """x_eta = k_eta e_eta; Gamma_c = k_yw (x_eta - y_w). Returns (x_eta, Gamma_c)."""
    x_eta = (k_eta * e_eta_rad[0], k_eta * e_eta_rad[1], k_eta * e_eta_rad[2])
    return x_eta, angular_momentum_torque(x_eta, y_w, k_yw)


def angular_momentum_torque(y_w_set: Vector, y_w: Vector, k_yw: float) -> Vector3:
    """The innermost loop: Gamma_c = k_yw (y_w,set - y_w). Its setpoint is the attitude
    loop's output x_eta, or I_b w_s for a body-rate setpoint."""
    return (k_yw * (y_w_set[0] - y_w[0]), k_yw * (y_w_set[1] - y_w[1]),
            k_yw * (y_w_set[2] - y_w[2]))
