"""The lead compensator (tau s + 1)/(T s + 1) on each rotor command (Fig. 5).

The state is kept as Python floats and :meth:`LeadCompensator.update_list`
works on a list of floats: on four channels the arithmetic is far cheaper than
numpy's fixed cost per operation. ``update`` is the array form of the same.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete


class LeadCompensator:
    """(tau s + 1)/(T s + 1), T < tau, discretised at Ts with Tustin's method.

    Its pole cancels the rotor lag T_i = T_c,i / (tau s + 1) of eq. 17 and puts
    a faster one at T. One first-order section per channel; the coefficients
    are computed once by scipy.signal.cont2discrete.
    """

    def __init__(self, tau_s: float, T_s: float, Ts_s: float, channels: int = 4):
        if not 0.0 < T_s < tau_s:
            raise ValueError(f"lead compensator needs 0 < T < tau, got T={T_s}, tau={tau_s}")
        num, den, _ = cont2discrete(([tau_s, 1.0], [T_s, 1.0]), Ts_s, method="bilinear")
        num = np.ravel(num)
        self.b0, self.b1 = float(num[0] / den[0]), float(num[1] / den[0])
        self.a1 = float(den[1] / den[0])
        self._u = self._y = [0.0] * channels

    def reset(self, steady_value: np.ndarray | float) -> None:
        """Start in steady state at this input (unit DC gain: output = input)."""
        self._u = self._y = _broadcast(steady_value, len(self._y))

    @property
    def output(self) -> np.ndarray:
        return np.array(self._y)

    def update(self, u: np.ndarray) -> np.ndarray:
        return np.array(self.update_list(np.asarray(u, dtype=float).tolist()))

    def update_list(self, u: list[float]) -> list[float]:
        """:meth:`update` on a list of floats (one per channel); returns the new output.
        Unrolled for the four rotors (a third of the cost of the loop)."""
        b0, b1, a1 = self.b0, self.b1, self.a1
        if len(u) == 4 == len(self._y):
            (u0, u1, u2, u3), (p0, p1, p2, p3), (y0, y1, y2, y3) = u, self._u, self._y
            y = [b0 * u0 + b1 * p0 - a1 * y0, b0 * u1 + b1 * p1 - a1 * y1,
                 b0 * u2 + b1 * p2 - a1 * y2, b0 * u3 + b1 * p3 - a1 * y3]
        else:
            y = [b0 * ui + b1 * up - a1 * yp for ui, up, yp in zip(u, self._u, self._y)]
        self._u, self._y = u, y
        return y

    def frequency_response(self, w_rad_s: np.ndarray, Ts_s: float) -> np.ndarray:
        """The discrete filter's response at e^{j w Ts} (for checks and docs)."""
        z = np.exp(1j * np.asarray(w_rad_s) * Ts_s)
        return (self.b0 + self.b1 / z) / (1.0 + self.a1 / z)


class NoLead:
    """The identity in the lead compensator's place, for a plant without rotor lag."""

    def __init__(self, channels: int = 4):
        self._y = [0.0] * channels

    @property
    def output(self) -> np.ndarray:
        return np.array(self._y)

    def reset(self, steady_value: np.ndarray | float) -> None:
        self._y = _broadcast(steady_value, len(self._y))

    def update(self, u: np.ndarray) -> np.ndarray:
        self._y = np.asarray(u, dtype=float).tolist()
        return u

    def update_list(self, u: list[float]) -> list[float]:
        self._y = u
        return u


def _broadcast(value: np.ndarray | float, channels: int) -> list[float]:
    """A scalar or one value per channel as a list of ``channels`` floats."""
    return np.broadcast_to(np.asarray(value, dtype=float), (channels,)).tolist()


def make_lead(tau_s: float, T_s: float, Ts_s: float, enabled: bool = True) -> LeadCompensator | NoLead:
    return LeadCompensator(tau_s, T_s, Ts_s) if enabled else NoLead()
