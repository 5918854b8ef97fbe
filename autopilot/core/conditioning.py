"""Setpoint conditioning (Fig. 1): a rate limiter, then a critically damped filter.

The position setpoint zeta_s first goes through :class:`RateLimiter`, which
moves an intermediate point toward it along the straight line at no more than
``v_max`` (a limit on the vector norm, so the direction of flight is kept), and
then through :class:`SecondOrderFilter`, a critically damped second-order
filter that does not overshoot. :class:`YawFilter` is the same filter on the
yaw setpoint, taking the short way around.

Why plain floats: these blocks run once per control step on 3-vectors, where
numpy's fixed cost per operation (about 1 us) is many times the arithmetic.
Their state is kept as Python floats and each block has a ``*_xyz`` / float
entry point that the controller's hot path uses; the array methods
(``update``, ``value``) wrap them and give the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import cont2discrete

from .limits import wrap_pi


def _floats(a) -> list[float]:
    """A 1-D sequence as a list of Python floats (``tolist`` is the cheap path for arrays)."""
    return np.asarray(a, dtype=float).tolist()


class RateLimiter:
    """Limit the speed of a vector setpoint to ``v_max`` (norm), sampled at Ts."""

    def __init__(self, v_max_m_s: float, Ts_s: float, initial: np.ndarray):
        self.Ts_s = Ts_s
        self.set_speed(v_max_m_s)
        self.reset(initial)

    def set_speed(self, v_max_m_s: float) -> None:
        """The speed used when a step gives none (its state is kept)."""
        self.v_max_m_s = v_max_m_s
        self.step_max = v_max_m_s * self.Ts_s

    @property
    def value(self) -> np.ndarray:
        return np.array(self._value)

    def reset(self, value: np.ndarray) -> None:
        self._value = tuple(_floats(value))

    def update(self, target: np.ndarray) -> np.ndarray:
        return np.array(self.update_xyz(*_floats(target)))

    def update_xyz(self, x: float, y: float, z: float,
                   v_max_m_s: float | None = None) -> tuple[float, float, float]:
        """:meth:`update` on a 3-vector given as floats; returns the new value. ``v_max_m_s``
        overrides the speed for this step."""
        step_max = self.step_max if v_max_m_s is None else v_max_m_s * self.Ts_s
        vx, vy, vz = self._value
        dx, dy, dz = x - vx, y - vy, z - vz
        distance_sq = dx * dx + dy * dy + dz * dz
        if distance_sq <= step_max * step_max:
            self._value = (x, y, z)
        else:
            s = step_max / math.sqrt(distance_sq)
            self._value = (vx + dx * s, vy + dy * s, vz + dz * s)
        return self._value


class SecondOrderFilter:
    """Critically damped filter w_f^2 / (s + w_f)^2 per axis, discretised exactly (ZOH) at Ts.

    The state is the filtered value and its rate; ``reset`` puts the filter at
    rest on a value, so a step from rest never overshoots. A filter built on a
    scalar filters scalars, one built on a vector filters vectors of that length.
    """

    def __init__(self, w_f_rad_s: float, Ts_s: float, initial: np.ndarray | float):
        A = np.array([[0.0, 1.0], [-w_f_rad_s**2, -2.0 * w_f_rad_s]])
        B = np.array([[0.0], [w_f_rad_s**2]])
        Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), Ts_s, method="zoh")
        (self._a00, self._a01), (self._a10, self._a11) = Ad.tolist()
        self._b0, self._b1 = Bd[:, 0].tolist()
        self.reset(initial)

    @property
    def value(self) -> np.ndarray:
        return self._as_input(self._value)

    @property
    def rate(self) -> np.ndarray:
        return self._as_input(self._rate)

    def _as_input(self, values: list[float]):
        return np.float64(values[0]) if self._scalar else np.array(values)

    def reset(self, value: np.ndarray | float) -> None:
        value = np.asarray(value, dtype=float)
        self._scalar = value.ndim == 0
        self._value = [float(value)] if self._scalar else value.tolist()    # filtered value
        self._rate = [0.0] * len(self._value)                                # and its rate

    def update(self, u: np.ndarray | float) -> np.ndarray:
        if self._scalar:
            return np.float64(self.update_float(float(u)))
        return np.array(self.update_list(_floats(u)))

    def update_list(self, u: list[float]) -> list[float]:
        """:meth:`update` of a vector filter on a list of floats; returns the new value."""
        if len(u) == 3:
            return self.update_xyz(*u)
        a00, a01, a10, a11, b0, b1 = (self._a00, self._a01, self._a10, self._a11,
                                      self._b0, self._b1)
        v, r = self._value, self._rate
        self._value = [a00 * vi + a01 * ri + b0 * ui for vi, ri, ui in zip(v, r, u)]
        self._rate = [a10 * vi + a11 * ri + b1 * ui for vi, ri, ui in zip(v, r, u)]
        return self._value

    def update_xyz(self, x: float, y: float, z: float) -> list[float]:
        """:meth:`update_list` of a 3-vector filter, unrolled (a third of the cost
        of the loop; the position filter runs every control step)."""
        a00, a01, a10, a11, b0, b1 = (self._a00, self._a01, self._a10, self._a11,
                                      self._b0, self._b1)
        (v0, v1, v2), (r0, r1, r2) = self._value, self._rate
        self._value = [a00 * v0 + a01 * r0 + b0 * x, a00 * v1 + a01 * r1 + b0 * y,
                       a00 * v2 + a01 * r2 + b0 * z]
        self._rate = [a10 * v0 + a11 * r0 + b1 * x, a10 * v1 + a11 * r1 + b1 * y,
                      a10 * v2 + a11 * r2 + b1 * z]
        return self._value

    def update_float(self, u: float) -> float:
        """:meth:`update` of a scalar filter on a float; returns the new value."""
        v, r = self._value[0], self._rate[0]
        value = self._a00 * v + self._a01 * r + self._b0 * u
        self._rate[0] = self._a10 * v + self._a11 * r + self._b1 * u
        self._value[0] = value
        return value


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
        return self._filter._value[0]

    def reset(self, psi_rad: float) -> None:
        self._filter.reset(psi_rad)

    def update(self, psi_s_rad: float) -> float:
        current = self._filter._value[0]
        target = current + wrap_pi(psi_s_rad - current)
        return wrap_pi(self._filter.update_float(target))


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
        return np.array(self.update_position_xyz(*_floats(zeta_s_ned_m)))

    def update_position_xyz(self, x: float, y: float, z: float,
                            v_max_m_s: float | None = None) -> list[float]:
        """:meth:`update_position` on floats; returns zeta_d as a list of 3 floats.
        ``v_max_m_s`` is the rate limiter's speed this step (None: its own)."""
        return self.position_filter.update_xyz(*self.rate_limiter.update_xyz(x, y, z, v_max_m_s))

    def update_yaw(self, psi_s_rad: float) -> float:
        return self.yaw_filter.update(psi_s_rad)
