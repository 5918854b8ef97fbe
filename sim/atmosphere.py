"""The ISA troposphere of the simulated barometer: pressure and temperature at an
altitude, and the altitude of a pressure."""

from __future__ import annotations

__all__ = ["isa_baro", "isa_altitude_m"]

_P0_HPA = 1013.25
_K = 2.25577e-5         # 1/m
_N = 5.25588


def isa_baro(alt_m: float):
    """``(pressure_hPa, temperature_degC)`` of the ISA troposphere at ``alt_m`` AMSL
    (pressure 0 above 44.3 km, where the troposphere formula ends)."""
    base = max(1.0 - _K * alt_m, 0.0)
    return _P0_HPA * base ** _N, 15.0 - 0.0065 * alt_m


def isa_altitude_m(pressure_hPa: float) -> float:
    """The altitude AMSL of a pressure in the ISA troposphere (the inverse of :func:`isa_baro`;
    a negative pressure counts as 0)."""
    return (1.0 - (max(pressure_hPa, 0.0) / _P0_HPA) ** (1.0 / _N)) / _K
