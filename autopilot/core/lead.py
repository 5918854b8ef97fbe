"""The lead compensator (tau s + 1)/(T s + 1) on each rotor command (Fig. 5)."""

from __future__ import annotations

import numpy as np

from .messages import Vector

ROTORS = 4


class LeadCompensator:
    """(tau s + 1)/(T s + 1), T < tau, discretised at Ts with Tustin's method.

    Its pole cancels the rotor lag T_i = T_c,i / (tau s + 1) of eq. 17 and puts
    a faster one at T. One first-order section per rotor,
    y(k) = b0 u(k) + b1 u(k-1) - a1 y(k-1); the coefficients are computed once, by
    Tustin's s = (2/Ts)(z - 1)/(z + 1) on the first-order section: b0 = (2 tau + Ts)/(2 T + Ts),
    b1 = (Ts - 2 tau)/(2 T + Ts), a1 = (Ts - 2 T)/(2 T + Ts), what
    ``scipy.signal.cont2discrete(..., method="bilinear")`` gives (tests/core/test_lead.py checks
    the two agree; scipy.signal is not imported for it: 1.3 s of the autopilot's start).
    """

    def __init__(self, tau_s: float, T_s: float, Ts_s: float):
        if not 0.0 < T_s < tau_s:
            raise ValueError(f"lead compensator needs 0 < T < tau, got T={T_s}, tau={tau_s}")
        d = 2.0 * T_s + Ts_s
        self.b0, self.b1 = (2.0 * tau_s + Ts_s) / d, (Ts_s - 2.0 * tau_s) / d
        self.a1 = (Ts_s - 2.0 * T_s) / d
        self._u = self._y = [0.0] * ROTORS

    def reset(self, steady_value: Vector | float) -> None:
        """Start in steady state at this input (unit DC gain: output = input)."""
        self._u = self._y = _per_rotor(steady_value)

    @property
    def output(self) -> tuple[float, ...]:
        return tuple(self._y)

    def update(self, u: Vector) -> list[float]:
        """One step on the four rotor commands; returns the new output."""
        b0, b1, a1 = self.b0, self.b1, self.a1
        (u0, u1, u2, u3), (p0, p1, p2, p3), (y0, y1, y2, y3) = u, self._u, self._y
        y = [b0 * u0 + b1 * p0 - a1 * y0, b0 * u1 + b1 * p1 - a1 * y1,
             b0 * u2 + b1 * p2 - a1 * y2, b0 * u3 + b1 * p3 - a1 * y3]
        self._u, self._y = u, y
        return y

    def frequency_response(self, w_rad_s: np.ndarray, Ts_s: float) -> np.ndarray:
        """The discrete filter's response at e^{j w Ts} (for checks and docs)."""
        z = np.exp(1j * np.asarray(w_rad_s) * Ts_s)
        return (self.b0 + self.b1 / z) / (1.0 + self.a1 / z)


class NoLead:
    """The identity in the lead compensator's place, for a plant without rotor lag."""

    def __init__(self):
        self._y = [0.0] * ROTORS

    @property
    def output(self) -> tuple[float, ...]:
        return tuple(self._y)

    def reset(self, steady_value: Vector | float) -> None:
        self._y = _per_rotor(steady_value)

    def update(self, u: Vector) -> Vector:
        self._y = u
        return u


def _per_rotor(value: Vector | float) -> list[float]:
    """A scalar or one value per rotor as a list of four floats."""
    return np.broadcast_to(np.asarray(value, dtype=float), (ROTORS,)).tolist()


def make_lead(tau_s: float, T_s: float, Ts_s: float, enabled: bool = True) -> LeadCompensator | NoLead:
    return LeadCompensator(tau_s, T_s, Ts_s) if enabled else NoLead()
