"""Small helpers shared by the simulator tests."""

from __future__ import annotations

from airframes import G_M_S2


def hover_thrust_N(airframe) -> float:
    """Per-rotor thrust that balances the weight."""
    return airframe.physical.m_kg * G_M_S2 / 4.0
