"""The simulator's PX4-named parameters (SIM_*), shared by both ends of the HIL link.

The simulator owns their values (``python -m sim --param NAME=VALUE``, or a PARAM_SET on
the HIL link, answered with PARAM_VALUE); the autopilot declares the same names, defaults
and ranges in its parameter table so that ground stations set them as on PX4, and
forwards them (docs/hil-link.md, *SIM_\\* parameters*). Names, units, defaults and
ranges are PX4's (``battery_simulator``, ``sensor_gps_sim``).

On the wire INT32 values travel byte-wise in PARAM_SET/PARAM_VALUE's float field (the C
union ``mavlink_param_union_t``, as PX4 encodes them); :func:`decode` also takes an INT32
parameter sent as REAL32 with an integral value.
"""

from __future__ import annotations

import math
import struct
from typing import NamedTuple

from pymavlink.dialects.v20 import common as _mavlink

__all__ = ["SimParam", "SIM_PARAMS", "BY_NAME", "check", "parse_assignment", "encode", "decode",
           "int32_to_float", "float_to_int32"]

INT32, REAL32 = _mavlink.MAV_PARAM_TYPE_INT32, _mavlink.MAV_PARAM_TYPE_REAL32


class SimParam(NamedTuple):
    name: str
    type: type              # int (INT32) or float (REAL32)
    default: float | int
    min: float | int
    max: float | int
    unit: str
    description: str

    @property
    def param_type(self) -> int:
        """The MAV_PARAM_TYPE on the wire."""
        return INT32 if self.type is int else REAL32


SIM_PARAMS = (
    SimParam("SIM_BAT_ENABLE", int, 1, 0, 1, "",
             "Simulated battery on (1) or off (0: no BATTERY_STATUS, as an external battery)"),
    SimParam("SIM_BAT_DRAIN", float, 60.0, 1.0, 86400.0, "s",
             "Time to drain the simulated battery from full to empty at hover thrust"),
    SimParam("SIM_BAT_MIN_PCT", float, 50.0, 0.0, 100.0, "%",
             "The simulated battery's charge never goes below this"),
    SimParam("SIM_GPS_USED", int, 10, 0, 50, "",
             "Satellites used by the simulated GPS; below 4 it has no fix"),
)
"""Every SIM_* parameter, in PARAM_VALUE index order."""

BY_NAME = {p.name: p for p in SIM_PARAMS}


def check(param: SimParam, value: float) -> float | int:
    """``value`` as ``param``'s type if it is in range (integral for INT32); ValueError with a
    one-line reason otherwise."""
    if not math.isfinite(value):
        raise ValueError(f"{param.name}: {value} is not a finite number")
    if param.type is int:
        if value != int(value):
            raise ValueError(f"{param.name}: expected an integer, got {value:g}")
        value = int(value)
    else:
        value = float(value)
    if not param.min <= value <= param.max:
        raise ValueError(f"{param.name}: {value:g} is outside [{param.min:g}, {param.max:g}]"
                         f"{' ' + param.unit if param.unit else ''}")
    return value


def parse_assignment(text: str) -> tuple[str, float | int]:
    """``(name, value)`` of ``NAME=VALUE`` for a SIM_* parameter, checked; ValueError with a
    one-line reason otherwise."""
    name, eq, raw = text.partition("=")
    name = name.strip().upper()
    if not eq:
        raise ValueError(f"expected NAME=VALUE (e.g. SIM_BAT_DRAIN=120), got {text!r}")
    if name not in BY_NAME:
        raise ValueError(f"unknown simulator parameter {name!r} (one of {', '.join(BY_NAME)})")
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"{name}: expected a number, got {raw.strip()!r}") from None
    return name, check(BY_NAME[name], value)


def int32_to_float(value: int) -> float:
    """The float whose bits are this INT32 (byte-wise encoding)."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def float_to_int32(value: float) -> int:
    """The INT32 whose bits this float carries (byte-wise decoding)."""
    return struct.unpack("<i", struct.pack("<f", value))[0]


def encode(param: SimParam, value: float | int) -> float:
    """PARAM_VALUE.param_value of ``value`` (INT32 byte-wise)."""
    return int32_to_float(int(value)) if param.type is int else float(value)


def decode(param: SimParam, param_value: float, param_type: int) -> float | int:
    """The checked value a PARAM_SET carries (INT32 byte-wise, or REAL32 with an integral
    value for an INT32 parameter); ValueError with a one-line reason otherwise."""
    if param_type == INT32 and param.type is int:
        return check(param, float_to_int32(param_value))
    if param_type == REAL32:
        return check(param, param_value)
    raise ValueError(f"{param.name}: MAV_PARAM_TYPE {param_type} sent, "
                     f"{param.param_type} ({'INT32' if param.type is int else 'REAL32'}) expected")
