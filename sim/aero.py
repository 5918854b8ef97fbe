"""Aerodynamic effects: blade flapping, rotor drag (H-force) and parasitic body drag.

The model and the source of every coefficient are in ``docs/aerodynamics.md``.
Per rotor ``i`` at ``r_i = (delta ARM_X, delta ARM_Y, -h)`` (FRD; ``h`` is the
rotor plane's height above the centre of gravity), with ``v_i`` the hub's
velocity relative to the air in body axes (``v_air + w x r_i``) and ``s_i`` the
length of its in-plane part ``(v_ix, v_iy)``:

- flapping: the disk tilts by ``a1s = k_f s_i`` away from ``(v_ix, v_iy)``, so the
  thrust ``T_i`` gives ``T_i sin(a1s)`` in-plane against the motion and
  ``T_i cos(a1s)`` along -z; the hub spring adds ``k_beta a1s`` about
  ``e_z x v_i / s_i`` (nose-up when flying forwards);
- H-force: ``-k_H T_i (v_ix, v_iy)``;
- every force acts at the hub, so the moment is ``r_i x F_i`` (for the tilted
  in-plane force that is ``T_i h sin(a1s)``, the thrust-tilt moment), plus the
  reaction torque of eq. (14) about z;
- body drag at the centre of gravity: ``-c_D |v_air| v_air``.
"""

from __future__ import annotations

import math

from ._jit import kernel
from .params import P_CD, P_DELTA, P_DRAG, P_FLAPPING, P_H, P_KBETA, P_KF, P_KH, P_KT
from .rotor import ARM_X, ARM_Y, YAW_SIGN
from .state import N_ROTORS, T1, WX, WY, WZ

__all__ = ["rotor_wrench", "body_drag"]

_S_SMALL_M_S = 1e-9   # below this in-plane speed, sin(k_f s) / s is replaced by its limit k_f


@kernel
def rotor_wrench(x, u_air, v_air, w_air, p):
    """Force and moment of the four rotors with flapping and H-force, body FRD.

    Parameters
    ----------
    x : kernel vector
        State (rotor thrusts and body rates are used).
    u_air, v_air, w_air : float
        Velocity of the centre of gravity relative to the air, body FRD, m/s.
    p : kernel vector
        Parameters; ``p[P_FLAPPING]`` and ``p[P_DRAG]`` switch the effects.

    Returns
    -------
    (fx, fy, fz, mx, my, mz) : floats, N and N m, body FRD.
    """
    wx, wy, wz = x[WX], x[WY], x[WZ]
    delta, rz, Kt = p[P_DELTA], -p[P_H], p[P_KT]
    k_f = p[P_KF] * p[P_FLAPPING]
    k_beta_f = p[P_KBETA] * k_f
    k_H = p[P_KH] * p[P_DRAG]
    fx = fy = fz = mx = my = mz = 0.0
    for i in range(N_ROTORS):
        T = x[T1 + i]
        rx, ry = ARM_X[i] * delta, ARM_Y[i] * delta
        vx = u_air + wy * rz - wz * ry          # in-plane hub velocity: v_air + w x r_i
        vy = v_air + wz * rx - wx * rz
        s = math.sqrt(vx * vx + vy * vy)
        a1s = k_f * s
        sin_a1s_per_s = math.sin(a1s) / s if s > _S_SMALL_M_S else k_f
        c = -T * (sin_a1s_per_s + k_H)          # in-plane force per m/s of hub speed
        Fx, Fy, Fz = c * vx, c * vy, -T * math.cos(a1s)
        fx += Fx
        fy += Fy
        fz += Fz
        mx += ry * Fz - rz * Fy - k_beta_f * vy
        my += rz * Fx - rx * Fz + k_beta_f * vx
        mz += rx * Fy - ry * Fx + YAW_SIGN[i] * Kt * T
    return fx, fy, fz, mx, my, mz


@kernel
def body_drag(n_air, e_air, d_air, p):
    """Parasitic drag ``-c_D |v_air| v_air`` in N, in the frame of the velocity given."""
    c = -p[P_CD] * p[P_DRAG] * math.sqrt(n_air * n_air + e_air * e_air + d_air * d_air)
    return c * n_air, c * e_air, c * d_air
