"""The batch kernel: many verification flights at once, one column per vehicle.

:func:`run_steps` advances every vehicle of a batch through control steps ``k0 .. k1 - 1``
of a flight. Each step runs, for every vehicle still flying, the control law of
``autopilot.core`` and the sector monitor (:func:`_control`), one control period of
physics, the measurement, and run_verification's tracking error and divergence test
(:func:`_finish`).

The control law is ``FlightController.step`` (with a PositionSetpoint) and
``StabilityMonitor.update`` transcribed on floats, operation for operation in the same
order (docs/control-law.md lists the blocks), so a vehicle's commands and sector sums are
the same floating-point numbers as in :func:`verification.run.run_verification`.

Physics, two paths:

- effects without ``flapping`` and ``drag``: the rigid body, the rotor lag with the thrust
  saturation and RK4 of :mod:`sim.dynamics` / :mod:`sim.physics`, written out over blocks of
  vehicles (:func:`_rk4_blocks`; the block buffer of :mod:`verification.batch.layout`) so
  that the loops over vehicles vectorise. Without aerodynamic effects the thrust acts along
  body -z and drag is zero; the terms the simulator multiplies by those zeros are left out,
  which changes no result (adding an exact zero to a non-zero number gives that number).
  Resting on the ground and lifting off are in the vectorised step too; touching down,
  quantized commands and measurement noise go through the simulator's own compiled
  functions, per vehicle (:func:`sim.ground.touch_down`, :func:`sim.digital.quantize_thrust`,
  :func:`sim.digital.corrupt_into`). Wind acts only through the aerodynamic effects, so
  without them it changes nothing here.
- with ``flapping`` or ``drag``: each vehicle's period is the simulator's own
  :func:`sim.period.run_period` (one vehicle at a time, as fast as the simulator).
"""

from __future__ import annotations

import math

from sim.attitude import euler_from_quaternion
from sim.digital import D_BITS, corrupt_into, quantize_thrust
from sim.ground import touch_down
from sim.measurement import N_SIGNALS, N_Y
from sim.params import C_HELD, C_NEW, P_TMAX
from sim.period import run_period
from sim.state import N_ROTORS, N_X, PD, PE, PN, QW, QX, QY, QZ, VD, VE, VN, WX, WY, WZ
from sim.state import T1 as T_1

from ._jit import inline, kernel
from .layout import (B_LANDED, B_P, B_U, B_X, BLOCK_ROWS, C_EPS, C_FORGET, C_G, C_HOVER, C_IX, C_IY, C_IZ,
                     C_K_ETA, C_K_VI, C_K_YW, C_K_ZETA, LANES, C_LEAD_A1, C_LEAD_B0, C_LEAD_B1, C_LEAD_ON, C_M, C_MIX, C_PF,
                     C_TILT_FLOOR, C_TILT_MAX, C_TMAX, C_V_MAX, C_YF, N_MEASURED, S_DIVERGED,
                     S_E2, S_EFINAL, S_EMAX, S_LU, S_LY, S_NE, S_PFR, S_PFV, S_PSI_CONT,
                     S_PSI_PREV, S_RL, S_T_END, S_TV, S_TVW, S_XX, S_XXW, S_Y0, S_YFR, S_YFV,
                     S_YX, S_YXW)

DIVERGED_ERROR_M = 50.0                     # verification.run.DIVERGED_ERROR_M
DIVERGED_TILT_RAD = math.radians(85.0)      # verification.run.DIVERGED_TILT_RAD

# flags of run_steps
F_AERO, F_QUANTIZE, F_CORRUPT = 1, 2, 4


@inline
def _wrap_pi(a):
    """autopilot.core.limits.wrap_pi."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@inline
def _sector_update(S, v, loop, first, forget, x0, x1, x2, y0, y1, y2):
    """SectorEstimate.update of one loop."""
    o = S_Y0 + 3 * loop
    if first:
        S[o, v], S[o + 1, v], S[o + 2, v] = y0, y1, y2
    z0, z1, z2 = S[o, v], S[o + 1, v], S[o + 2, v]
    yx = (y0 - z0) * x0 + (y1 - z1) * x1 + (y2 - z2) * x2
    xx = x0 * x0 + x1 * x1 + x2 * x2
    S[S_YX + loop, v] += yx
    S[S_XX + loop, v] += xx
    S[S_YXW + loop, v] = forget * S[S_YXW + loop, v] + yx
    S[S_XXW + loop, v] = forget * S[S_XXW + loop, v] + xx


@inline
def _violated(k, yx, xx, eps):
    """Corollary 1 (stability.corollary1) says VIOLATED for a = yx / xx, reported once xx > eps."""
    if not xx > eps:
        return False                        # insufficient excitation
    a = yx / xx
    if k <= 0.0:
        return True
    if a >= 0.0:
        return False
    return not k < -1.0 / a


@inline
def _clamp(x, lo, hi):
    """limits.sigma_c / sigma: a comparison each way, a NaN passes through."""
    return lo if x < lo else (hi if x > hi else x)


@inline
def _filter(C, S, c, sv, sr, v, u):
    """SecondOrderFilter.update: coefficients at C[c:c+6], value at S[sv], rate at S[sr]."""
    val, rate = S[sv, v], S[sr, v]
    S[sv, v] = C[c, v] * val + C[c + 1, v] * rate + C[c + 4, v] * u
    S[sr, v] = C[c + 2, v] * val + C[c + 3, v] * rate + C[c + 5, v] * u
    return S[sv, v]


@kernel
def _control(v, k, t_after, Ts, meas, zs, psi_s, C, S, cmd, zd):
    """FlightController.step with a PositionSetpoint, then StabilityMonitor.update, for vehicle
    ``v`` at control step ``k``. Writes the rotor commands into ``cmd[v, C_NEW:]`` and zeta_d
    into ``zd[:, v]``; records the first violation of each loop at ``t_after``."""
    z0, z1, z2 = meas[0, v], meas[1, v], meas[2, v]
    vI0, vI1, vI2 = meas[3, v], meas[4, v], meas[5, v]
    eta0, eta1, eta2 = meas[6, v], meas[7, v], meas[8, v]
    w0, w1, w2 = meas[9, v], meas[10, v], meas[11, v]
    # conditioning.RateLimiter.update (the step's v_max is the configured one)
    step_max = C[C_V_MAX, v] * Ts
    x, y, z = zs[0], zs[1], zs[2]
    vx, vy, vz = S[S_RL, v], S[S_RL + 1, v], S[S_RL + 2, v]
    dx, dy, dz = x - vx, y - vy, z - vz
    distance_sq = dx * dx + dy * dy + dz * dz
    if distance_sq <= step_max * step_max:
        r0, r1, r2 = x, y, z
    else:
        s = step_max / math.sqrt(distance_sq)
        r0, r1, r2 = vx + dx * s, vy + dy * s, vz + dz * s
    S[S_RL, v], S[S_RL + 1, v], S[S_RL + 2, v] = r0, r1, r2
    # the position filters, then inertial.position_to_velocity
    zd0 = _filter(C, S, C_PF, S_PFV, S_PFR, v, r0)
    zd1 = _filter(C, S, C_PF, S_PFV + 1, S_PFR + 1, v, r1)
    zd2 = _filter(C, S, C_PF, S_PFV + 2, S_PFR + 2, v, r2)
    k_zeta = C[C_K_ZETA, v]
    xz0, xz1, xz2 = k_zeta * (zd0 - z0), k_zeta * (zd1 - z1), k_zeta * (zd2 - z2)
    # conditioning.YawFilter.update
    current = S[S_YFV, v]
    psi_d = _wrap_pi(_filter(C, S, C_YF, S_YFV, S_YFR, v, current + _wrap_pi(psi_s - current)))
    # inertial.velocity_to_force
    k_vI = C[C_K_VI, v]
    xv0, xv1, xv2 = k_vI * (xz0 - vI0), k_vI * (xz1 - vI1), k_vI * (xz2 - vI2)
    f_x, f_y, f_z = xv0, xv1, xv2 - C[C_M, v] * C[C_G, v]
    # inertial.force_to_attitude (eq. 16 as corrected, sigma_c, collective thrust)
    f_z_cap = -0.1 * C[C_HOVER, v]
    f_z_att = f_z_cap if f_z_cap < f_z else f_z
    s_psi, c_psi = math.sin(eta2), math.cos(eta2)
    tilt_max = C[C_TILT_MAX, v]
    phi_set = _clamp(s_psi * f_x / f_z_att - c_psi * f_y / f_z_att, -tilt_max, tilt_max)
    theta_set = _clamp(c_psi * f_x / f_z_att + s_psi * f_y / f_z_att, -tilt_max, tilt_max)
    tilt = math.cos(eta0) * math.cos(eta1)
    tilt_floor = C[C_TILT_FLOOR, v]
    tilt = tilt_floor if tilt < tilt_floor else tilt
    T_c = -f_z / tilt
    T_c = T_c if T_c > 0.0 else 0.0                       # max(0.0, T_c)
    # attitude.attitude_error, attitude.attitude_torque
    yw0, yw1, yw2 = C[C_IX, v] * w0, C[C_IY, v] * w1, C[C_IZ, v] * w2
    k_eta, k_yw = C[C_K_ETA, v], C[C_K_YW, v]
    xe0, xe1 = k_eta * (phi_set - eta0), k_eta * (theta_set - eta1)
    xe2 = k_eta * _wrap_pi(psi_d - eta2)
    g0, g1, g2 = k_yw * (xe0 - yw0), k_yw * (xe1 - yw1), k_yw * (xe2 - yw2)
    # mixer.Mixer.mix, lead.LeadCompensator.update (or NoLead), limits.sigma
    t = 0.25 * T_c
    lead_on = C[C_LEAD_ON, v] != 0.0
    b0, b1, a1, Tmax = C[C_LEAD_B0, v], C[C_LEAD_B1, v], C[C_LEAD_A1, v], C[C_TMAX, v]
    for i in range(N_ROTORS):
        o = C_MIX + 4 * i
        u = C[o, v] * g0 + C[o + 1, v] * g1 + C[o + 2, v] * g2 + t
        if lead_on:
            out = b0 * u + b1 * S[S_LU + i, v] - a1 * S[S_LY + i, v]
            S[S_LU + i, v] = u
        else:
            out = u
        S[S_LY + i, v] = out
        cmd[v, C_NEW + i] = _clamp(out, 0.0, Tmax)
    zd[0, v], zd[1, v], zd[2, v] = zd0, zd1, zd2
    # the continuous yaw of the attitude loop's y
    psi_cont = S[S_PSI_CONT, v] + _wrap_pi(eta2 - S[S_PSI_PREV, v])
    S[S_PSI_CONT, v], S[S_PSI_PREV, v] = psi_cont, eta2
    # StabilityMonitor.update (the first sample after the reset is y(0))
    first, forget = k == 0, C[C_FORGET, v]
    _sector_update(S, v, 0, first, forget, g0, g1, g2, yw0, yw1, yw2)
    _sector_update(S, v, 1, first, forget, xe0, xe1, xe2, eta0, eta1, psi_cont)
    _sector_update(S, v, 2, first, forget, xv0, xv1, xv2, vI0, vI1, vI2)
    _sector_update(S, v, 3, first, forget, xz0, xz1, xz2, z0, z1, z2)
    gains = (k_yw, k_eta, k_vI, k_zeta)
    for loop in range(4):
        eps = C[C_EPS + loop, v]
        if math.isnan(S[S_TV + loop, v]) and _violated(gains[loop], S[S_YX + loop, v],
                                                      S[S_XX + loop, v], eps):
            S[S_TV + loop, v] = t_after
        if math.isnan(S[S_TVW + loop, v]) and _violated(gains[loop], S[S_YXW + loop, v],
                                                       S[S_XXW + loop, v], eps):
            S[S_TVW + loop, v] = t_after


@inline
def _at(v, row):
    """Index of vehicle ``v``'s ``row`` in the block buffer B (layout.B_*)."""
    return ((v // LANES) * BLOCK_ROWS + row) * LANES + v % LANES


@inline
def _rigid_body(x, c1, c2, c3, c4, m, g, Ixx, Iyy, Izz, delta, Kt, tau, Tmax):
    """sim.dynamics.derivative_into without aerodynamic effects, on a state tuple, under the
    rotor commands c1..c4. The thrust is (0, 0, -T) in the body frame, so only the third
    column of R(q) is used (sim.attitude.body_to_ned with x = y = 0); the drag terms are zero.
    Eq. 14 and eq. 17 (sim.rotor.wrench_eq14, thrust_rate with sigma) are written out: a call
    into the simulator's compiled functions would keep the loop over lanes from vectorising."""
    pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wx, wy, wz, T1, T2, T3, T4 = x
    mx, my, mz, T = delta * (T4 - T2), delta * (T1 - T3), Kt * (-T1 + T2 - T3 + T4), T1 + T2 + T3 + T4
    z = -T
    return (vn, ve, vd,
            2.0 * (qx * qz + qw * qy) * z / m,
            2.0 * (qy * qz - qw * qx) * z / m,
            g + (1.0 - 2.0 * (qx * qx + qy * qy)) * z / m,
            0.5 * (-qx * wx - qy * wy - qz * wz),
            0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy - qx * wz + qz * wx),
            0.5 * (qw * wz + qx * wy - qy * wx),
            (mx + (Iyy - Izz) * wy * wz) / Ixx,
            (my + (Izz - Ixx) * wz * wx) / Iyy,
            (mz + (Ixx - Iyy) * wx * wy) / Izz,
            (min(max(c1, 0.0), Tmax) - T1) / tau,
            (min(max(c2, 0.0), Tmax) - T2) / tau,
            (min(max(c3, 0.0), Tmax) - T3) / tau,
            (min(max(c4, 0.0), Tmax) - T4) / tau)


@inline
def _stage(x, h, k):
    """x + h k on state tuples (sim.integrate.rk4_stepper's stages)."""
    return (x[0] + h * k[0], x[1] + h * k[1], x[2] + h * k[2], x[3] + h * k[3], x[4] + h * k[4], x[5] + h * k[5], x[6] + h * k[6], x[7] + h * k[7], x[8] + h * k[8], x[9] + h * k[9], x[10] + h * k[10], x[11] + h * k[11], x[12] + h * k[12], x[13] + h * k[13], x[14] + h * k[14], x[15] + h * k[15], x[16] + h * k[16])


@inline
def _rk4_sum(x, h6, k1, k2, k3, k4):
    """x + h/6 (k1 + 2 (k2 + k3) + k4), sim.integrate.rk4_stepper's update."""
    return (x[0] + h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
            x[1] + h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
            x[2] + h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
            x[3] + h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
            x[4] + h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
            x[5] + h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
            x[6] + h6 * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6]),
            x[7] + h6 * (k1[7] + 2.0 * (k2[7] + k3[7]) + k4[7]),
            x[8] + h6 * (k1[8] + 2.0 * (k2[8] + k3[8]) + k4[8]),
            x[9] + h6 * (k1[9] + 2.0 * (k2[9] + k3[9]) + k4[9]),
            x[10] + h6 * (k1[10] + 2.0 * (k2[10] + k3[10]) + k4[10]),
            x[11] + h6 * (k1[11] + 2.0 * (k2[11] + k3[11]) + k4[11]),
            x[12] + h6 * (k1[12] + 2.0 * (k2[12] + k3[12]) + k4[12]),
            x[13] + h6 * (k1[13] + 2.0 * (k2[13] + k3[13]) + k4[13]),
            x[14] + h6 * (k1[14] + 2.0 * (k2[14] + k3[14]) + k4[14]),
            x[15] + h6 * (k1[15] + 2.0 * (k2[15] + k3[15]) + k4[15]),
            x[16] + h6 * (k1[16] + 2.0 * (k2[16] + k3[16]) + k4[16]))


@inline
def _load(B, a):
    """The state tuple of the lane at ``a`` (its B_X row) of the block buffer."""
    L = LANES
    return (B[a + 0 * L], B[a + 1 * L], B[a + 2 * L], B[a + 3 * L], B[a + 4 * L], B[a + 5 * L], B[a + 6 * L], B[a + 7 * L], B[a + 8 * L], B[a + 9 * L], B[a + 10 * L], B[a + 11 * L], B[a + 12 * L], B[a + 13 * L], B[a + 14 * L], B[a + 15 * L], B[a + 16 * L])


@kernel
def _rk4_blocks(B, flying, dt):
    """One physics step of every block with a vehicle ``flying``: sim.physics.run_physics's
    step without aerodynamic effects. Each lane's step is computed on local values (tuples),
    so the loop over a block's lanes vectorises; the block offset comes from the loop counter,
    so every index is known to be non-negative (no wrap-around test).

    Airborne: RK4 (sim.integrate.rk4_stepper), then the quaternion renormalised
    (sim.physics._normalise_quaternion). Landed (sim.ground): it lifts off if the free-flight
    dynamics accelerate it upwards (k1's down component < 0, sim.ground.lifts_off) and takes
    the airborne step; else the landed step, RK4 of the rotor lag alone, whose rotor thrusts
    are the airborne step's (they depend on the thrusts and commands only) and whose other
    states are x + 0.0 (the simulator adds RK4's zero increments too). Touching down is left
    to the caller (_physics_fast)."""
    L = LANES
    half = 0.5 * dt
    h6 = dt / 6.0
    for b in range(len(flying)):
        if not flying[b]:
            continue
        o = b * (BLOCK_ROWS * L)
        for lane in range(L):
            xa, pa, ua = o + B_X * L + lane, o + B_P * L + lane, o + B_U * L + lane
            la = o + B_LANDED * L + lane
            m, g, Ixx, Iyy, Izz = B[pa], B[pa + L], B[pa + 2 * L], B[pa + 3 * L], B[pa + 4 * L]
            delta, Kt, tau, Tmax = B[pa + 5 * L], B[pa + 6 * L], B[pa + 7 * L], B[pa + 8 * L]
            c1, c2, c3, c4 = B[ua], B[ua + L], B[ua + 2 * L], B[ua + 3 * L]
            x = _load(B, xa)
            k1 = _rigid_body(x, c1, c2, c3, c4, m, g, Ixx, Iyy, Izz, delta, Kt, tau, Tmax)
            k2 = _rigid_body(_stage(x, half, k1), c1, c2, c3, c4, m, g, Ixx, Iyy, Izz, delta, Kt,
                             tau, Tmax)
            k3 = _rigid_body(_stage(x, half, k2), c1, c2, c3, c4, m, g, Ixx, Iyy, Izz, delta, Kt,
                             tau, Tmax)
            k4 = _rigid_body(_stage(x, dt, k3), c1, c2, c3, c4, m, g, Ixx, Iyy, Izz, delta, Kt,
                             tau, Tmax)
            pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wx, wy, wz, T1, T2, T3, T4 = _rk4_sum(
                x, h6, k1, k2, k3, k4)
            s = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
            ground = B[la] != 0.0 and not k1[VD] < 0.0
            B[xa + PN * L] = x[PN] + 0.0 if ground else pn
            B[xa + PE * L] = x[PE] + 0.0 if ground else pe
            B[xa + PD * L] = x[PD] + 0.0 if ground else pd
            B[xa + VN * L] = x[VN] + 0.0 if ground else vn
            B[xa + VE * L] = x[VE] + 0.0 if ground else ve
            B[xa + VD * L] = x[VD] + 0.0 if ground else vd
            B[xa + QW * L] = x[QW] + 0.0 if ground else qw * s
            B[xa + QX * L] = x[QX] + 0.0 if ground else qx * s
            B[xa + QY * L] = x[QY] + 0.0 if ground else qy * s
            B[xa + QZ * L] = x[QZ] + 0.0 if ground else qz * s
            B[xa + WX * L] = x[WX] + 0.0 if ground else wx
            B[xa + WY * L] = x[WY] + 0.0 if ground else wy
            B[xa + WZ * L] = x[WZ] + 0.0 if ground else wz
            B[xa + T_1 * L], B[xa + (T_1 + 1) * L] = T1, T2
            B[xa + (T_1 + 2) * L], B[xa + (T_1 + 3) * L] = T3, T4
            B[la] = 1.0 if ground else 0.0


@kernel
def _below_ground(B, blocks):
    """How many lanes have down > 0 (a count, so that the loop vectorises)."""
    L = LANES
    count = 0
    for b in range(blocks):
        o = b * (BLOCK_ROWS * L) + (B_X + PD) * L
        for lane in range(L):
            count += 1 if B[o + lane] > 0.0 else 0
    return count


@kernel
def _physics_fast(B, landed, active, flying, cmd, n_late, n, dt, x1, N):
    """One control period of ``n`` physics steps for every ``active`` vehicle, without
    aerodynamic effects (sim.physics.run_physics; see _rk4_blocks): the held command for the
    first ``n_late[v]`` steps (jitter), then the new one. A vehicle that reaches the ground
    is put on it by sim.ground.touch_down itself."""
    L = LANES
    for b in range(N // L):
        flying[b] = False
        for lane in range(L):
            flying[b] = flying[b] or active[b * L + lane]
    late = 0
    for v in range(N):
        B[_at(v, B_LANDED)] = 1.0 if landed[v] else 0.0
        late = max(late, n_late[v])
        c = C_HELD if n_late[v] > 0 else C_NEW
        for i in range(N_ROTORS):
            B[_at(v, B_U + i)] = cmd[v, c + i]
    for j in range(n):
        if 0 < j <= late:                       # jitter: the new commands from step n_late on
            for v in range(N):
                if n_late[v] == j:
                    for i in range(N_ROTORS):
                        B[_at(v, B_U + i)] = cmd[v, C_NEW + i]
        _rk4_blocks(B, flying, dt)
        if _below_ground(B, len(flying)) == 0:
            continue
        for v in range(N):
            if active[v] and B[_at(v, B_X + PD)] > 0.0:     # airborne, reaches the ground
                for i in range(N_X):
                    x1[i] = B[_at(v, B_X + i)]
                touch_down(x1)
                for i in range(N_X):
                    B[_at(v, B_X + i)] = x1[i]
                B[_at(v, B_LANDED)] = 1.0
    for v in range(N):
        landed[v] = B[_at(v, B_LANDED)] != 0.0
        for i in range(N_ROTORS):
            cmd[v, C_HELD + i] = cmd[v, C_NEW + i]


@kernel
def _finish(v, t_after, pn, pe, pd, roll, pitch, S, zd, B, X0, cmd, cmd0, landed, active):
    """run_verification after each period: the tracking error |zeta_d - zeta| and the
    divergence test; a diverged vehicle stops (its results kept) and is parked in its
    initial state. Returns 1 if it flies on."""
    d0, d1, d2 = zd[0, v] - pn, zd[1, v] - pe, zd[2, v] - pd
    e = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    S[S_E2, v] += e * e
    if not e <= S[S_EMAX, v]:
        S[S_EMAX, v] = e
    S[S_EFINAL, v] = e
    S[S_NE, v] += 1.0
    S[S_T_END, v] = t_after
    if e <= DIVERGED_ERROR_M and not (abs(roll) > DIVERGED_TILT_RAD or abs(pitch) > DIVERGED_TILT_RAD):
        return 1
    S[S_DIVERGED, v] = 1.0
    active[v] = False
    for i in range(N_X):
        B[_at(v, B_X + i)] = X0[v, i]
    for i in range(2 * N_ROTORS):
        cmd[v, i] = cmd0[v, i]
    landed[v] = False
    return 0


@kernel
def run_steps(k0, k1, Ts, n, dt, delay, flags, zs, psis, C, S, B, X0, landed, active, cmd, cmd0, P,
              D, gust, wind_noise, normal, n_late_chunk, hist, zd, blocks, x1, y1, Y, calm):
    """Control steps ``k0 .. k1 - 1`` of every ``active`` vehicle; returns how many still fly.

    ``zs``, ``psis``: the flight's raw setpoints per control step; ``C``, ``S``: constants and
    state (:mod:`verification.batch.layout`); ``B``: the block buffer holding the simulator's
    state vectors (layout.B_*), ``X0`` (vehicles x N_X) the initial ones; ``landed``;
    ``cmd`` (vehicles x 8): held and new rotor commands (sim.params ``C_HELD``, ``C_NEW``),
    ``cmd0`` the initial ones; ``P``, ``D``: each vehicle's simulator parameter and
    digital-effect vectors; ``gust`` (vehicles x 3); per control step of this chunk
    (``k - k0``): ``wind_noise`` (vehicles x 3 n per step), ``normal`` (vehicles x N_SIGNALS
    per step), ``n_late_chunk`` (vehicles x steps); ``hist``: the last ``delay + 1``
    measurements (a ring indexed by sample number, each N_MEASURED x vehicles); the rest are
    work arrays. ``flags``: F_AERO, F_QUANTIZE, F_CORRUPT. The number of vehicles is a
    multiple of LANES.
    """
    N = len(active)
    aero, quantize, corrupt = flags & F_AERO != 0, flags & F_QUANTIZE != 0, flags & F_CORRUPT != 0
    ring = delay + 1
    n_noise = N_SIGNALS if corrupt else 0
    flying = 0
    for k in range(k0, k1):
        kk = k - k0
        t0 = (k * n) * dt
        t_after = ((k + 1) * n) * dt
        meas = hist[max(k - delay, 0) % ring]
        for v in range(N):
            if active[v]:
                _control(v, k, t_after, Ts, meas, zs[k], psis[k], C, S, cmd, zd)
        n_late = n_late_chunk[:, kk]
        out = hist[(k + 1) % ring]
        normal_k = normal[:, n_noise * kk:n_noise * (kk + 1)]
        flying = 0
        if aero:
            for v in range(N):
                if not active[v]:
                    continue
                for i in range(N_X):
                    x1[i] = B[_at(v, B_X + i)]
                landed[v] = run_period(x1, landed[v], cmd[v], n_late[v], n, t0, P[v], D[v],
                                       gust[v], wind_noise[v, 3 * n * kk:3 * n * (kk + 1)],
                                       normal_k[v] if corrupt else calm[:N_SIGNALS], Y[v])
                for i in range(N_X):
                    B[_at(v, B_X + i)] = x1[i]
                o = N_Y if corrupt else 0
                for i in range(N_MEASURED):
                    out[i, v] = Y[v, o + i]
                flying += _finish(v, t_after, Y[v, 0], Y[v, 1], Y[v, 2], Y[v, 6], Y[v, 7], S, zd,
                                  B, X0, cmd, cmd0, landed, active)
        else:
            if quantize:
                for v in range(N):
                    quantize_thrust(cmd[v], C_NEW, P[v, P_TMAX], D[v, D_BITS])
            _physics_fast(B, landed, active, blocks, cmd, n_late, n, dt, x1, N)
            for v in range(N):
                if not active[v]:
                    continue
                for i in range(N_X):
                    x1[i] = B[_at(v, B_X + i)]
                roll, pitch, yaw = euler_from_quaternion(x1[QW], x1[QX], x1[QY], x1[QZ])
                for i in range(6):
                    y1[i] = x1[i]
                y1[6], y1[7], y1[8] = roll, pitch, yaw
                for i in range(3):
                    y1[9 + i] = x1[WX + i]
                if corrupt:
                    corrupt_into(y1, normal_k[v], D[v])
                    for i in range(N_MEASURED):
                        out[i, v] = y1[N_Y + i]
                else:
                    for i in range(N_MEASURED):
                        out[i, v] = y1[i]
                flying += _finish(v, t_after, x1[PN], x1[PE], x1[PD], roll, pitch, S, zd, B, X0,
                                  cmd, cmd0, landed, active)
        if flying == 0:
            break
    return flying
