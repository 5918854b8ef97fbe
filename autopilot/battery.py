"""A simple simulated battery, for BATTERY_STATUS and SYS_STATUS.

Pure and deliberately simple: the current follows the momentum-theory power
law of the commanded thrust, I = I_idle + I_hover (T / (m g))^1.5 while armed,
with I_hover = 10 A per kg of vehicle; the voltage falls linearly with the
charge used from 4.2 V to 3.5 V per cell, minus the internal resistance drop.
It never stops the vehicle; it only reports.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class BatteryReading:
    voltage_V: float
    current_A: float
    consumed_mAh: float
    remaining_pct: int


class Battery:
    def __init__(self, mass_kg: float, cells: int = 4, capacity_mAh: float = 5000.0,
                 idle_A: float = 0.5, resistance_ohm: float = 0.02):
        self.cells, self.capacity_mAh = cells, capacity_mAh
        self.idle_A, self.resistance_ohm = idle_A, resistance_ohm
        self.hover_A = 10.0 * mass_kg
        self.consumed_mAh = 0.0
        self.current_A = 0.0

    def update(self, dt_s: float, thrust_fraction_of_weight: float | None) -> None:
        """Integrate over dt; ``None`` thrust means disarmed (idle current only)."""
        load = 0.0 if thrust_fraction_of_weight is None else max(thrust_fraction_of_weight, 0.0) ** 1.5
        self.current_A = self.idle_A + self.hover_A * load
        self.consumed_mAh = min(self.capacity_mAh, self.consumed_mAh + self.current_A * dt_s / 3.6)

    def reading(self) -> BatteryReading:
        remaining = 1.0 - self.consumed_mAh / self.capacity_mAh
        voltage = self.cells * (3.5 + 0.7 * remaining) - self.resistance_ohm * self.current_A
        return BatteryReading(voltage, self.current_A, self.consumed_mAh, int(round(100 * remaining)))
