"""The fixed-step physics loop: held motor commands, wind, ground, RK4, renormalisation."""

from __future__ import annotations

import math

from ._jit import kernel, zeros
from .dynamics import derivative
from .ground import landed_derivative, lifts_off, touch_down
from .integrate import rk4_stepper
from .params import (N_U, P_GUST_A, P_GUST_BD, P_GUST_BE, P_GUST_BN, P_WIND_D, P_WIND_E,
                     P_WIND_N, U_CMD, U_WIND_D, U_WIND_E, U_WIND_N)
from .state import N_ROTORS, N_X, PD, QW, QX, QY, QZ

__all__ = ["run_physics"]

_flight_step = rk4_stepper(derivative)
_landed_step = rk4_stepper(landed_derivative)


@kernel
def run_physics(x, landed, cmd_before, cmd_after, n_late, n_steps, t0, dt, p, gust, noise):
    """Advance the state ``n_steps`` physics steps of ``dt``, in place.

    Parameters
    ----------
    x : kernel vector
        State vector, updated in place.
    landed : bool
        Ground contact at the start.
    cmd_before, cmd_after : kernel vectors of 4 thrust commands, N
        ``cmd_before`` is held for the first ``n_late`` steps (sample-time jitter),
        ``cmd_after`` for the rest.
    t0, dt : float
        Time of the first step and the step, s.
    p : kernel vector
        Parameters (:mod:`sim.params`).
    gust : kernel vector of 3
        Gust velocity NED, updated in place (:mod:`sim.wind`).
    noise : kernel vector of ``3 n_steps``
        Standard normal samples driving the gust filter.

    Returns
    -------
    bool : ground contact at the end.
    """
    u = zeros(N_U)
    for k in range(n_steps):
        cmd = cmd_before if k < n_late else cmd_after
        for i in range(N_ROTORS):
            u[U_CMD + i] = cmd[i]
        u[U_WIND_N] = p[P_WIND_N] + gust[0]
        u[U_WIND_E] = p[P_WIND_E] + gust[1]
        u[U_WIND_D] = p[P_WIND_D] + gust[2]
        t = t0 + k * dt
        if landed and lifts_off(t, x, u, p):
            landed = False
        if landed:
            x_next = _landed_step(t, x, u, dt, p)
        else:
            x_next = _flight_step(t, x, u, dt, p)
            _normalise_quaternion(x_next)
        for i in range(N_X):
            x[i] = x_next[i]
        if not landed and x[PD] > 0.0:
            touch_down(x)
            landed = True
        a = p[P_GUST_A]
        gust[0] = a * gust[0] + p[P_GUST_BN] * noise[3 * k]
        gust[1] = a * gust[1] + p[P_GUST_BE] * noise[3 * k + 1]
        gust[2] = a * gust[2] + p[P_GUST_BD] * noise[3 * k + 2]
    return landed


@kernel
def _normalise_quaternion(x):
    """Project the integrated quaternion back onto unit norm."""
    s = 1.0 / math.sqrt(x[QW] * x[QW] + x[QX] * x[QX] + x[QY] * x[QY] + x[QZ] * x[QZ])
    x[QW] *= s
    x[QX] *= s
    x[QY] *= s
    x[QZ] *= s
