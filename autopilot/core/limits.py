"""Saturations and angle wrapping: sigma_c, sigma, wrap_pi.

The clamps are comparisons rather than ``min``/``max`` calls (several times
cheaper). Both comparisons are false for NaN, so a NaN passes through, as it
does through ``min(max(x, lo), hi)``.
"""

from __future__ import annotations

import math

from .messages import Vector


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def sigma_c(angle_rad: float, limit_rad: float) -> float:
    """sigma_c: clamp a roll or pitch setpoint to [-limit, limit] (the paper: pi/4)."""
    return -limit_rad if angle_rad < -limit_rad else (limit_rad if angle_rad > limit_rad else angle_rad)


def sigma(thrust_N: Vector, Tmax_N: float) -> tuple[list[float], tuple[bool, bool, bool, bool]]:
    """sigma: clamp each of the four rotor thrust commands to [0, Tmax]; report which
    were clipped (a NaN command stays NaN and is reported as clipped)."""
    t0, t1, t2, t3 = thrust_N
    c0, c1, c2, c3 = clipped = [0.0 if t < 0.0 else (Tmax_N if t > Tmax_N else t) for t in thrust_N]
    return clipped, (c0 != t0, c1 != t1, c2 != t2, c3 != t3)
