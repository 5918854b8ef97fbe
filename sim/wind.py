"""Wind: a constant mean plus seeded gusts (first-order Gauss-Markov per NED axis).

The gust of each axis is white Gaussian noise through ``1 / (tau s + 1)``, scaled
to a stationary standard deviation ``sigma``. That is the form of the Dryden
longitudinal spectrum (``tau = L / V``), used here for all three axes. It is
discretised exactly at the physics step ``dt`` and held over each step::

    g[k+1] = a g[k] + sigma sqrt(1 - a^2) n[k],   a = exp(-dt / tau),  n ~ N(0, 1)

The noise ``n`` comes from a seeded ``numpy.random.Generator``; the first gust
``g[0]`` is drawn from the stationary distribution, so the statistics hold from
``t = 0``. The recursion itself runs in :func:`sim.physics.run_physics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Wind", "initial_gust"]


@dataclass(frozen=True, slots=True)
class Wind:
    """Wind statistics, used when the ``wind`` effect is on.

    The defaults are a light breeze for verification runs, not a measured
    climate: a 2.2 m/s mean blowing towards north-north-east (from SSW),
    with gusts of 0.5 m/s (horizontal) and 0.25 m/s (vertical) standard deviation
    and a 2 s correlation time.

    Attributes
    ----------
    mean_ned_m_s : 3 floats
        Velocity of the air w.r.t. the ground, NED (the direction it blows *to*).
    gust_std_ned_m_s : 3 floats
        Stationary standard deviation of the gust on each NED axis.
    gust_tau_s : float
        Correlation time of the gusts (Dryden L / V).
    """

    mean_ned_m_s: tuple[float, float, float] = (2.0, 1.0, 0.0)
    gust_std_ned_m_s: tuple[float, float, float] = (0.5, 0.5, 0.25)
    gust_tau_s: float = 2.0

    def __post_init__(self):
        if len(self.mean_ned_m_s) != 3 or len(self.gust_std_ned_m_s) != 3:
            raise ValueError("Wind: mean_ned_m_s and gust_std_ned_m_s need 3 values (N, E, D)")
        if not all(math.isfinite(v) for v in self.mean_ned_m_s):
            raise ValueError(f"Wind: mean_ned_m_s must be finite, got {self.mean_ned_m_s}")
        if not all(math.isfinite(s) and s >= 0.0 for s in self.gust_std_ned_m_s):
            raise ValueError(f"Wind: gust_std_ned_m_s must be >= 0, got {self.gust_std_ned_m_s}")
        if not (math.isfinite(self.gust_tau_s) and self.gust_tau_s > 0.0):
            raise ValueError(f"Wind: gust_tau_s must be positive, got {self.gust_tau_s}")


def initial_gust(wind: Wind, rng: np.random.Generator) -> list[float]:
    """A gust drawn from the stationary distribution of the filter, NED m/s."""
    n = rng.standard_normal(3)
    return [float(s * v) for s, v in zip(wind.gust_std_ned_m_s, n)]
