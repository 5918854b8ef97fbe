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
