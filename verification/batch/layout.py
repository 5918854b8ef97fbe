"""Row indices of the batch kernel's arrays (one column per vehicle: ``array[ROW, vehicle]``).

``C``: the controller's and the monitor's constants, from each vehicle's
:class:`~autopilot.params.ParamStore` (read from the very objects ``autopilot.core`` builds:
the setpoint filters' and the lead compensator's coefficients, the mixer's inverse).
``S``: the controller's, the monitor's and the flight's state. The physics state is the
simulator's own vector (:mod:`sim.state`), kept in the block buffer B below.
"""

from __future__ import annotations

# ---- C: constants --------------------------------------------------------------------------
(C_K_YW, C_K_ETA, C_K_VI, C_K_ZETA, C_V_MAX,
 C_PF, C_YF) = 0, 1, 2, 3, 4, 5, 11              # filters: a00, a01, a10, a11, b0, b1
C_M, C_G, C_HOVER, C_TILT_MAX, C_TILT_FLOOR = 17, 18, 19, 20, 21
C_IX, C_IY, C_IZ = 22, 23, 24
C_MIX = 25                                        # the mixer's inverse, rows T1..T4: 4 x 4
C_LEAD_B0, C_LEAD_B1, C_LEAD_A1, C_LEAD_ON, C_TMAX = 41, 42, 43, 44, 45
C_EPS = 46                                        # eps_min per loop (Loop order)
C_FORGET = 50
N_CONST = 51

# ---- S: state ------------------------------------------------------------------------------
S_RL = 0                  # rate limiter value (3)
S_PFV, S_PFR = 3, 6       # position filters: value (3), rate (3)
S_YFV, S_YFR = 9, 10      # yaw filter: value, rate
S_LU, S_LY = 11, 15       # lead compensator: last input (4), last output (4)
S_PSI_PREV, S_PSI_CONT = 19, 20
S_Y0 = 21                 # monitor: y(0) of each loop (4 x 3)
S_YX, S_XX, S_YXW, S_XXW = 33, 37, 41, 45   # <y, x>_T, ||x_T||^2 and the windowed pair, per loop
S_TV, S_TVW = 49, 53      # time of the first violation per loop (NaN: none), cumulative / windowed
S_E2, S_EMAX, S_EFINAL, S_NE = 57, 58, 59, 60   # tracking: sum of e^2, max, last, samples
S_T_END, S_DIVERGED = 61, 62
N_STATE = 63

N_MEASURED = 12           # what the controller reads: position, velocity, Euler angles, body rates

# ---- B: the physics of the fast path, in blocks of LANES vehicles ----------------------------
# Block b holds rows of LANES floats (one per vehicle b LANES + lane), at
# B[(b BLOCK_ROWS + row) LANES + lane]: every offset within a block is a constant, so the
# loops over a block's lanes vectorise (numpy arrays' runtime strides would keep them from it).
LANES = 8
B_X = 0                   # the simulator's state vector (sim.state, N_X rows)
B_U = 17                  # the rotor commands acting over this physics step (4)
B_P = 21                  # m, g, Ixx, Iyy, Izz, delta, Kt, tau, Tmax of the plant
B_LANDED = 30             # 1.0 while the vehicle rests on the ground (sim.ground)
BLOCK_ROWS = 31
