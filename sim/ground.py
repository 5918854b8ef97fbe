"""Ground contact: a flat ground at ``down = 0`` that the vehicle rests on.

A landed vehicle is held by its landing gear: position, attitude and velocity
are frozen (no sinking, sliding or tipping, whatever the wind or the motors do)
while the rotor lag keeps running. It lifts off as soon as the free-flight
dynamics would accelerate it upwards, i.e. when the thrust (plus aerodynamic
forces) exceeds the weight. An airborne vehicle that reaches ``down >= 0`` touches
down: it is put on the ground, at rest, levelled with its yaw kept (the gear
levels it), so it can neither go below ground nor bounce.
"""

from __future__ import annotations

import math

from ._jit import kernel
from .attitude import euler_from_quaternion
from .dynamics import derivative_into
from .params import P_TAU, P_TMAX, U_CMD
from .rotor import thrust_rate
from .state import N_ROTORS, N_X, PD, QW, QX, QY, QZ, T1, VD, VN, WX, WZ

__all__ = ["landed_derivative_into", "lifts_off", "touch_down"]


@kernel
def landed_derivative_into(t, x, u, p, xdot):
    """Time derivative while landed, into ``xdot``: only the rotor lag (eq. 17) evolves."""
    for i in range(N_X):
        xdot[i] = 0.0
    tau, Tmax = p[P_TAU], p[P_TMAX]
    for i in range(N_ROTORS):
        xdot[T1 + i] = thrust_rate(x[T1 + i], u[U_CMD + i], tau, Tmax)


@kernel
def lifts_off(t, x, u, p, scratch):
    """True if the free-flight dynamics accelerate the landed vehicle upwards
    (``scratch``: a state-sized work vector)."""
    derivative_into(t, x, u, p, scratch)
    return scratch[VD] < 0.0


@kernel
def touch_down(x):
    """Put the vehicle on the ground in place: ``down = 0``, at rest, level, same yaw."""
    yaw = euler_from_quaternion(x[QW], x[QX], x[QY], x[QZ])[2]
    x[PD] = 0.0
    for i in range(VN, VD + 1):
        x[i] = 0.0
    for i in range(WX, WZ + 1):
        x[i] = 0.0
    x[QW], x[QX], x[QY], x[QZ] = math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)
