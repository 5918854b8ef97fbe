"""Saturations and angle wrapping: sigma_c, sigma, wrap_pi."""

from __future__ import annotations

import math

import numpy as np


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def sigma_c(angle_rad: float, limit_rad: float) -> float:
    """sigma_c: clamp a roll or pitch setpoint to [-limit, limit] (the paper: pi/4)."""
    return min(max(angle_rad, -limit_rad), limit_rad)


def sigma(thrust_N: np.ndarray, Tmax_N: float) -> tuple[np.ndarray, tuple[bool, ...]]:
    """sigma: clamp each rotor thrust command to [0, Tmax]; report which were clipped."""
    clipped = np.minimum(np.maximum(thrust_N, 0.0), Tmax_N)
    return clipped, tuple((clipped != thrust_N).tolist())


def sigma_list(thrust_N: list[float], Tmax_N: float) -> tuple[list[float], tuple[bool, ...]]:
    """:func:`sigma` on a list of floats, with comparisons instead of ``min``/``max``
    calls (4x cheaper). Both comparisons are false for NaN, so a NaN command stays
    NaN and is reported as clipped, as with ``np.maximum``/``np.minimum``."""
    clipped = [0.0 if t < 0.0 else (Tmax_N if t > Tmax_N else t) for t in thrust_N]
    if len(thrust_N) == 4:
        (c0, c1, c2, c3), (t0, t1, t2, t3) = clipped, thrust_N
        return clipped, (c0 != t0, c1 != t1, c2 != t2, c3 != t3)
    return clipped, tuple([c != t for c, t in zip(clipped, thrust_N)])
