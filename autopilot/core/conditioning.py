"""Setpoint conditioning (Fig. 1): a rate limiter, then a critically damped filter.

The position setpoint zeta_s first goes through :class:`RateLimiter`, which
moves an intermediate point toward it along the straight line at no more than
``v_max`` (a limit on the vector norm, so the direction of flight is kept), and
then through :class:`SecondOrderFilter`, a critically damped second-order
filter that does not overshoot. :class:`YawFilter` is the same filter on the
yaw setpoint, taking the short way around.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import cont2discrete

from .limits import wrap_pi


class RateLimiter:
    """Limit the speed of a vector setpoint to ``v_max`` (norm), sampled at Ts."""

    def __init__(self, v_max_m_s: float, Ts_s: float, initial: np.ndarray):
        self.step_max = v_max_m_s * Ts_s
        self.value = np.array(initial, dtype=float)

    def reset(self, value: np.ndarray) -> None:
        self.value = np.array(value, dtype=float)

    def update(self, target: np.ndarray) -> np.ndarray:
        delta = target - self.value
        distance_sq = float(delta @ delta)
        if distance_sq <= self.step_max * self.step_max:
            self.value = np.array(target, dtype=float)
        else:
            self.value = self.value + delta * (self.step_max / math.sqrt(distance_sq))
        return self.value


class SecondOrderFilter:
    """Critically damped filter w_f^2 / (s + w_f)^2 per axis, discretised exactly (ZOH) at Ts.

    The state is the filtered value and its rate; ``reset`` puts the filter at
    rest on a value, so a step from rest never overshoots.
    """

    def __init__(self, w_f_rad_s: float, Ts_s: float, initial: np.ndarray | float):
        A = np.array([[0.0, 1.0], [-w_f_rad_s**2, -2.0 * w_f_rad_s]])
        B = np.array([[0.0], [w_f_rad_s**2]])
        self._Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), Ts_s, method="zoh")
        self._Bd = Bd[:, 0]
        self.reset(initial)

    @property
    def value(self) -> np.ndarray:
        return self._state[0]

    @property
    def rate(self) -> np.ndarray:
        return self._state[1]

    def reset(self, value: np.ndarray | float) -> None:
        value = np.asarray(value, dtype=float)
        self._state = np.stack([value, np.zeros_like(value)])     # [value; rate]

    def update(self, u: np.ndarray | float) -> np.ndarray:
        self._state = self._Ad @ self._state + np.multiply.outer(self._Bd, u)
        return self._state[0]


class YawFilter:
    """The second-order filter on the yaw setpoint, the short way around.

    The filter runs on a continuous (unwrapped) angle; each new setpoint is
    moved by a multiple of 2 pi to within pi of the filter's value, so a
    setpoint crossing +-pi never makes the vehicle turn the long way.
    """

    def __init__(self, w_f_rad_s: float, Ts_s: float, initial_rad: float):
        self._filter = SecondOrderFilter(w_f_rad_s, Ts_s, initial_rad)

    @property
    def value(self) -> float:
        """The filter's continuous (unwrapped) yaw."""
        return float(self._filter.value)

    def reset(self, psi_rad: float) -> None:
        self._filter.reset(psi_rad)

    def update(self, psi_s_rad: float) -> float:
        current = self.value
        target = current + wrap_pi(psi_s_rad - current)
        return wrap_pi(float(self._filter.update(target)))


class SetpointConditioner:
    """zeta_s, psi_s -> zeta_d, psi_d: rate limiter, then the filters."""

    def __init__(self, v_max_m_s: float, w_f_rad_s: float, w_f_yaw_rad_s: float, Ts_s: float,
                 zeta0_ned_m: np.ndarray, psi0_rad: float):
        self.rate_limiter = RateLimiter(v_max_m_s, Ts_s, zeta0_ned_m)
        self.position_filter = SecondOrderFilter(w_f_rad_s, Ts_s, zeta0_ned_m)
        self.yaw_filter = YawFilter(w_f_yaw_rad_s, Ts_s, psi0_rad)

    def reset(self, zeta_ned_m: np.ndarray, psi_rad: float) -> None:
        """Put the conditioned setpoint at rest on the given pose (at arming)."""
        self.rate_limiter.reset(zeta_ned_m)
        self.position_filter.reset(zeta_ned_m)
        self.yaw_filter.reset(psi_rad)

    def hold_position(self, zeta_ned_m: np.ndarray) -> None:
        """Follow the vehicle while a velocity setpoint bypasses the position loop."""
        self.rate_limiter.reset(zeta_ned_m)
        self.position_filter.reset(zeta_ned_m)

    def update_position(self, zeta_s_ned_m: np.ndarray) -> np.ndarray:
        return self.position_filter.update(self.rate_limiter.update(zeta_s_ned_m))

    def update_yaw(self, psi_s_rad: float) -> float:
        return self.yaw_filter.update(psi_s_rad)
