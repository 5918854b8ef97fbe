"""The lead compensator (tau s + 1)/(T s + 1) on each rotor command (Fig. 5)."""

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
        self._u = np.zeros(channels)
        self._y = np.zeros(channels)

    def reset(self, steady_value: np.ndarray | float) -> None:
        """Start in steady state at this input (unit DC gain: output = input)."""
        self._u = np.broadcast_to(np.asarray(steady_value, dtype=float), self._u.shape).copy()
        self._y = self._u.copy()

    @property
    def output(self) -> np.ndarray:
        return self._y.copy()

    def update(self, u: np.ndarray) -> np.ndarray:
        y = self.b0 * u + self.b1 * self._u - self.a1 * self._y
        self._u, self._y = u, y
        return y

    def frequency_response(self, w_rad_s: np.ndarray, Ts_s: float) -> np.ndarray:
        """The discrete filter's response at e^{j w Ts} (for checks and docs)."""
        z = np.exp(1j * np.asarray(w_rad_s) * Ts_s)
        return (self.b0 + self.b1 / z) / (1.0 + self.a1 / z)


class NoLead:
    """The identity in the lead compensator's place, for a plant without rotor lag."""

    def __init__(self, channels: int = 4):
        self._y = np.zeros(channels)

    @property
    def output(self) -> np.ndarray:
        return self._y.copy()

    def reset(self, steady_value: np.ndarray | float) -> None:
        self._y = np.broadcast_to(np.asarray(steady_value, dtype=float), self._y.shape).copy()

    def update(self, u: np.ndarray) -> np.ndarray:
        self._y = u
        return u


def make_lead(tau_s: float, T_s: float, Ts_s: float, enabled: bool = True) -> LeadCompensator | NoLead:
    return LeadCompensator(tau_s, T_s, Ts_s) if enabled else NoLead()
