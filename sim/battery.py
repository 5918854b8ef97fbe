"""The simulated battery: it drains with the thrust the rotors actually produce.

Model (docs/hil-link.md, *BATTERY_STATUS*):

- The power of rotor i follows momentum theory, ``P_i ~ T_i^1.5``; relative to hover
  (every rotor at ``m g / 4``) the pack delivers ``p = sum_i (T_i / T_hover)^1.5 / 4``,
  with ``T_i`` the rotor-lag thrust of eq. (17): after the saturation, the lag and any
  motor failure. ``p`` is 1 at hover, 0 with the rotors stopped.
- The charge ``soc`` (1 full, 0 empty) falls at ``p / SIM_BAT_DRAIN`` per second (PX4's
  parameter: the time from full to empty at hover) and never below
  ``SIM_BAT_MIN_PCT / 100`` (raising it recharges at once, as in PX4).
- Current ``I = I_hover p``, with ``I_hover = hover_current_A_per_kg m``; the capacity is
  what the hover current drains in ``SIM_BAT_DRAIN`` s, so the current stays that of a
  real pack while the charge runs on PX4's accelerated clock.
- Voltage of a ``cells``-S LiPo: ``cells (v_empty + (v_full - v_empty) soc) - R I``
  (4.2 V to 3.5 V per cell, PX4's BAT_V_CHARGED/BAT_V_EMPTY defaults).
- Failures: OFF stops the reports (:attr:`Battery.reporting`); WRONG reports the empty
  pack (PX4's battery failure: the empty-cell voltage, 0 % remaining, the whole capacity
  consumed) while the true charge goes on.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import sqrt
from typing import NamedTuple

from mavkit.failures import OFF, OK, WRONG
from mavkit.sim_params import BY_NAME

__all__ = ["BatteryParams", "BatteryReading", "Battery"]


@dataclass(frozen=True)
class BatteryParams:
    """A 4S LiPo; the hover current per kg is a rule of thumb of small multirotors
    (about 150 W per kg at 14.8 V)."""

    cells: int = 4
    v_full_V: float = 4.2
    v_empty_V: float = 3.5
    resistance_ohm: float = 0.02
    hover_current_A_per_kg: float = 10.0


class BatteryReading(NamedTuple):
    voltage_V: float
    current_A: float
    consumed_mAh: float
    remaining_pct: int


class Battery:
    """The pack of a vehicle of ``mass_kg`` with rotors hovering at ``hover_thrust_N`` each.

    ``drain_s``, ``min_pct`` and ``enabled`` are SIM_BAT_DRAIN, SIM_BAT_MIN_PCT and
    SIM_BAT_ENABLE; ``failure`` is a FAILURE_TYPE (OK, OFF, WRONG).
    """

    def __init__(self, mass_kg: float, hover_thrust_N: float, params: BatteryParams = BatteryParams()):
        self.params = params
        self.hover_current_A = params.hover_current_A_per_kg * mass_kg
        self._inv_hover = 1.0 / hover_thrust_N
        self.drain_s = BY_NAME["SIM_BAT_DRAIN"].default
        self.enabled = bool(BY_NAME["SIM_BAT_ENABLE"].default)
        self.failure = OK
        self.soc = 1.0
        self.power = 0.0            # p of the last update, relative to hover
        self.min_pct = BY_NAME["SIM_BAT_MIN_PCT"].default

    @property
    def min_pct(self) -> float:
        return self._min_pct

    @min_pct.setter
    def min_pct(self, value: float) -> None:
        """SIM_BAT_MIN_PCT; a floor above the charge recharges to it at once (as PX4)."""
        self._min_pct = float(value)
        self.soc = max(self.soc, self._min_pct * 0.01)

    def relative_power(self, thrust_N) -> float:
        """``p`` of four rotor thrusts (N): 1 at hover."""
        k = self._inv_hover
        a, b, c, d = thrust_N           # >= 0: the lag of commands saturated to [0, Tmax]
        a, b, c, d = abs(a) * k, abs(b) * k, abs(c) * k, abs(d) * k
        return 0.25 * (a * sqrt(a) + b * sqrt(b) + c * sqrt(c) + d * sqrt(d))

    def update(self, dt_s: float, thrust_N) -> None:
        """Drain over ``dt_s`` ending with the rotor thrusts ``thrust_N`` (the power is the
        mean of the start and the end of the interval)."""
        power = self.relative_power(thrust_N)
        mean = 0.5 * (self.power + power)
        self.power = power
        self.soc = max(self.soc - mean * dt_s / self.drain_s, self._min_pct * 0.01)

    @property
    def reporting(self) -> bool:
        """Whether BATTERY_STATUS is sent (SIM_BAT_ENABLE and not failed OFF)."""
        return self.enabled and self.failure != OFF

    @property
    def capacity_mAh(self) -> float:
        return self.hover_current_A * self.drain_s / 3.6

    def reading(self) -> BatteryReading:
        """What the pack reports now (WRONG: the empty pack)."""
        p = self.params
        current, soc = self.hover_current_A * self.power, self.soc
        if self.failure == WRONG:
            return BatteryReading(p.cells * p.v_empty_V, current, self.capacity_mAh, 0)
        voltage = p.cells * (p.v_empty_V + (p.v_full_V - p.v_empty_V) * soc) - p.resistance_ohm * current
        return BatteryReading(voltage, current, (1.0 - soc) * self.capacity_mAh, round(100.0 * soc))
