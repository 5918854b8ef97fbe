"""Setpoint conditioning (Fig. 1): a rate limiter, then a critically damped filter.

The position setpoint zeta_s first goes through :class:`RateLimiter`, which
moves an intermediate point toward it along the straight line at no more than
``v_max`` (a limit on the vector norm, so the direction of flight is kept), and
then through a :class:`SecondOrderFilter` per axis, a critically damped
second-order filter that does not overshoot. :class:`YawFilter` is the same
filter on the yaw setpoint, taking the short way around.

The state is kept as Python floats and vectors as tuples of floats: on
3-vectors numpy's fixed cost per operation (about 1 us) is many times the
arithmetic (docs/control-law.md).
"""

from __future__ import annotations

import math


from .limits import wrap_pi
from .messages import Vector, Vector3, floats


class RateLimiter:
    """Limit the speed of a 3-vector setpoint to ``v_max`` (norm), sampled at Ts."""

    def __init__(self, v_max_m_s: float, Ts_s: float, initial: Vector):
        self.Ts_s = Ts_s
        self.set_speed(v_max_m_s)
        self.reset(initial)

    def set_speed(self, v_max_m_s: float) -> None:
        """The speed used when a step gives none (its state is kept)."""
        self.v_max_m_s = v_max_m_s
        self.step_max = v_max_m_s * self.Ts_s

    @property
    def value(self) -> Vector3:
        return self._value

    def reset(self, value: Vector) -> None:
        self._value = tuple(floats(value))

    def update(self, target: Vector, v_max_m_s: float | None = None) -> Vector3:
        """Move toward ``target`` by at most v_max Ts; returns the new value.
        ``v_max_m_s`` overrides the speed for this step."""
        step_max = self.step_max if v_max_m_s is None else v_max_m_s * self.Ts_s
        x, y, z = target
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
    """Critically damped filter w_f^2 / (s + w_f)^2 on one axis, discretised exactly (ZOH) at Ts.

    The state is the filtered value and its rate; ``reset`` puts the filter at
    rest on a value, so a step from rest never overshoots.

    With A = [[0, 1], [-w^2, -2w]] and B = [0, w^2]^T the ZOH discretisation has a closed form
    (a double pole at -w): Ad = e^{-wT} [[1 + wT, T], [-w^2 T, 1 - wT]] and
    Bd = [1 - e^{-wT} (1 + wT), w^2 T e^{-wT}]^T, what ``scipy.signal.cont2discrete(...,
    method="zoh")`` computes through a matrix exponential (tests/core/test_conditioning.py
    checks the two agree). Written out because importing scipy.signal took 1.3 s of the
    autopilot's 3 s start and 80 MB.
    """

    def __init__(self, w_f_rad_s: float, Ts_s: float, initial: float):
        w, T = float(w_f_rad_s), float(Ts_s)
        e = math.exp(-w * T)
        self._coefficients = (e * (1.0 + w * T), e * T, -e * w * w * T, e * (1.0 - w * T),
                              1.0 - e * (1.0 + w * T), w * w * T * e)
        self.reset(initial)

    def reset(self, value: float) -> None:
        self.value, self.rate = float(value), 0.0

    def update(self, u: float) -> float:
        """[value, rate](k+1) = Ad [value, rate](k) + Bd u(k); returns the new value."""
        a00, a01, a10, a11, b0, b1 = self._coefficients
        v, r = self.value, self.rate
        self.value = a00 * v + a01 * r + b0 * u
        self.rate = a10 * v + a11 * r + b1 * u
        return self.value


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
        return self._filter.value

    def reset(self, psi_rad: float) -> None:
        self._filter.reset(psi_rad)

    def update(self, psi_s_rad: float) -> float:
        current = self._filter.value
        target = current + wrap_pi(psi_s_rad - current)
        return wrap_pi(self._filter.update(target))


class SetpointConditioner:
    """zeta_s, psi_s -> zeta_d, psi_d: rate limiter, then the filters."""

    def __init__(self, v_max_m_s: float, w_f_rad_s: float, w_f_yaw_rad_s: float, Ts_s: float,
                 zeta0_ned_m: Vector, psi0_rad: float):
        self.rate_limiter = RateLimiter(v_max_m_s, Ts_s, zeta0_ned_m)
        self.position_filters = tuple(SecondOrderFilter(w_f_rad_s, Ts_s, z)
                                      for z in floats(zeta0_ned_m))        # north, east, down
        self.yaw_filter = YawFilter(w_f_yaw_rad_s, Ts_s, psi0_rad)

    @property
    def zeta_d_ned_m(self) -> Vector3:
        """The conditioned position setpoint (the position filters' values)."""
        return tuple(f.value for f in self.position_filters)

    def reset(self, zeta_ned_m: Vector, psi_rad: float) -> None:
        """Put the conditioned setpoint at rest on the given pose (at arming)."""
        self.hold_position(zeta_ned_m)
        self.yaw_filter.reset(psi_rad)

    def hold_position(self, zeta_ned_m: Vector) -> None:
        """Follow the vehicle while a velocity setpoint bypasses the position loop."""
        self.rate_limiter.reset(zeta_ned_m)
        for f, z in zip(self.position_filters, self.rate_limiter.value):
            f.reset(z)

    def update_position(self, zeta_s_ned_m: Vector, v_max_m_s: float | None = None) -> Vector3:
        """zeta_s -> zeta_d. ``v_max_m_s`` is the rate limiter's speed this step (None: its own)."""
        north, east, down = self.position_filters
        x, y, z = self.rate_limiter.update(zeta_s_ned_m, v_max_m_s)
        return north.update(x), east.update(y), down.update(z)

    def update_rate(self, zeta_s_dot_ned_m_s: Vector, v_max_m_s: float | None = None) -> Vector3:
        """The setpoint moved at a velocity: zeta_s = (the rate limiter's point) + zeta_s_dot Ts,
        then :meth:`update_position` (the limiter caps the speed at ``v_max_m_s``)."""
        Ts = self.rate_limiter.Ts_s
        x, y, z = self.rate_limiter.value
        vx, vy, vz = zeta_s_dot_ned_m_s
        return self.update_position((x + vx * Ts, y + vy * Ts, z + vz * Ts), v_max_m_s)

    def update_yaw(self, psi_s_rad: float) -> float:
        return self.yaw_filter.update(psi_s_rad)
