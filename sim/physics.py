"""The fixed-step physics loop: held motor commands, wind, ground, RK4, renormalisation."""

from __future__ import annotations

import math

from ._jit import kernel, zeros
from .dynamics import derivative_into
from .ground import landed_derivative_into, lifts_off, touch_down
from .integrate import rk4_stepper, rk4_workspace
from .params import (C_HELD, C_NEW, N_U, P_DT, P_GUST_A, P_GUST_BD, P_GUST_BE, P_GUST_BN,
                     P_WIND_D, P_WIND_E, P_WIND_N, U_CMD, U_WIND_D, U_WIND_E, U_WIND_N)
from .state import N_ROTORS, N_X, PD, QW, QX, QY, QZ, VN

__all__ = ["run_physics"]

_flight_step = rk4_stepper(derivative_into)
_landed_step = rk4_stepper(landed_derivative_into)


@kernel
def run_physics(x, landed, cmd, n_late, n_steps, t0, p, gust, noise, contact_dv):
    """Advance the state ``n_steps`` physics steps of ``p[P_DT]``, in place.

    Parameters
    ----------
    x : kernel vector
        State vector, updated in place.
    landed : bool
        Ground contact at the start.
    cmd : kernel vector of ``N_C`` thrust commands, N
        The held command (``C_HELD``) acts for the first ``n_late`` steps
        (sample-time jitter), the new one (``C_NEW``) for the rest.
    t0 : float
        Time of the first step, s.
    p : kernel vector
        Parameters (:mod:`sim.params`).
    gust : kernel vector of 3
        Gust velocity NED, updated in place (:mod:`sim.wind`).
    noise : kernel vector of ``3 n_steps``
        Standard normal samples driving the gust filter.
    contact_dv : kernel vector of 3
        Set to the velocity change NED (m/s) the ground imposed by touching down in these
        steps (zero without a touchdown): the impulse of the landing gear, which an
        accelerometer integrates (:func:`sim.period.run_period` puts it in the sample).

    Returns
    -------
    bool : ground contact at the end.
    """
    u = zeros(N_U)
    work = rk4_workspace(N_X)
    dt = p[P_DT]
    for i in range(3):
        contact_dv[i] = 0.0
    for k in range(n_steps):
        c = C_HELD if k < n_late else C_NEW
        for i in range(N_ROTORS):
            u[U_CMD + i] = cmd[c + i]
        u[U_WIND_N] = p[P_WIND_N] + gust[0]
        u[U_WIND_E] = p[P_WIND_E] + gust[1]
        u[U_WIND_D] = p[P_WIND_D] + gust[2]
        t = t0 + k * dt
        if landed and lifts_off(t, x, u, p, work[0]):
            landed = False
        if landed:
            _landed_step(t, x, u, dt, p, work)
        else:
            _flight_step(t, x, u, dt, p, work)
            _normalise_quaternion(x)
        if not landed and x[PD] > 0.0:
            for i in range(3):
                contact_dv[i] -= x[VN + i]      # the gear stops the vehicle: v -> 0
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
