"""The kernel's parameter vector ``p`` and input vector ``u``: layout and construction.

``p`` holds the airframe (Table I), its ``[aero]`` coefficients, the aerodynamic
effect switches, the physics step and the wind model's discrete-time
coefficients, as one flat float vector so that the compiled kernel needs no
objects. ``u`` holds what is constant over one physics step: the four thrust
commands and the wind. The command vector of a control period holds the
command held so far and the new one (``C_HELD``, ``C_NEW``).
"""

from __future__ import annotations

import math

from airframes import G_M_S2, Airframe

from ._jit import vector
from .wind import Wind

__all__ = ["make_params", "N_P", "N_U", "U_CMD", "U_WIND_N", "U_WIND_E", "U_WIND_D",
           "C_HELD", "C_NEW", "N_C"]

# p: airframe
P_M, P_G, P_IXX, P_IYY, P_IZZ = 0, 1, 2, 3, 4
P_DELTA, P_KT, P_TAU, P_TMAX = 5, 6, 7, 8
# p: [aero] coefficients and switches (1.0 on, 0.0 off)
P_H, P_KF, P_KBETA, P_KH, P_CD = 9, 10, 11, 12, 13
P_FLAPPING, P_DRAG = 14, 15
# p: wind, mean NED and first-order gust filter g[k+1] = a g[k] + b_i n[k]
P_WIND_N, P_WIND_E, P_WIND_D = 16, 17, 18
P_GUST_A, P_GUST_BN, P_GUST_BE, P_GUST_BD = 19, 20, 21, 22
P_DT = 23                      # physics step, s
N_P = 24

# u: thrust command of rotor i (1-based) at U_CMD + i - 1, then the wind (NED, m/s)
U_CMD = 0
U_WIND_N, U_WIND_E, U_WIND_D = 4, 5, 6
N_U = 7

# command vector of a control period: rotor i (1-based) at C_HELD + i - 1 and C_NEW + i - 1
C_HELD, C_NEW = 0, 4
N_C = 8


def make_params(airframe: Airframe, effects: frozenset, wind: Wind, dt_s: float):
    """The parameter vector for ``airframe`` with the given effects on.

    Parameters
    ----------
    airframe : Airframe
        Physical data (Table I) and ``[aero]`` coefficients.
    effects : frozenset of str
        Enabled effects; only ``flapping``, ``drag`` and ``wind`` matter here.
    wind : Wind
        Mean wind and gust statistics, used when ``"wind"`` is in ``effects``.
    dt_s : float
        Physics step, for the exact discretisation of the gust filter.
    """
    phys, aero = airframe.physical, airframe.aero
    p = [0.0] * N_P
    p[P_M], p[P_G] = phys.m_kg, G_M_S2
    p[P_IXX], p[P_IYY], p[P_IZZ] = phys.I_b_kg_m2
    p[P_DELTA], p[P_KT], p[P_TAU], p[P_TMAX] = phys.delta_m, phys.Kt_m, phys.tau_s, phys.Tmax_N
    p[P_H], p[P_KF], p[P_KBETA] = aero.h_m, aero.k_f_rad_s_m, aero.k_beta_Nm_rad
    p[P_KH], p[P_CD] = aero.k_H_s_m, aero.c_D_N_s2_m2
    p[P_FLAPPING] = 1.0 if "flapping" in effects else 0.0
    p[P_DRAG] = 1.0 if "drag" in effects else 0.0
    p[P_DT] = dt_s
    if "wind" in effects:
        p[P_WIND_N], p[P_WIND_E], p[P_WIND_D] = wind.mean_ned_m_s
        a = math.exp(-dt_s / wind.gust_tau_s)
        p[P_GUST_A] = a
        b = math.sqrt(1.0 - a * a)
        p[P_GUST_BN], p[P_GUST_BE], p[P_GUST_BD] = (b * s for s in wind.gust_std_ned_m_s)
    return vector(p)
