"""The error-state EKF's arithmetic on flat float arrays (``docs/estimation.md``, section 2).

Nominal state ``x`` (17): quaternion body FRD -> NED ``[w, x, y, z]``, velocity NED,
position NED, gyro bias (rad/s), accel bias (m/s^2), baro offset (m).
Error state (16): attitude error ``dtheta`` in body axes (``q_true = q * exp(dtheta/2)``),
then the same order. ``P`` is the 16 x 16 error covariance. ``hist`` holds past
``[t, position (3), velocity (3)]`` rows for delayed (GPS) measurements.

Written once in numpy array style; :func:`autopilot.estimation._jit.kernel` compiles
it with numba when available. Every function here is a kernel.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel

# nominal state x
X_Q, X_V, X_P, X_BG, X_BA, X_BB = 0, 4, 7, 10, 13, 16
N_X = 17
# error state
E_TH, E_V, E_P, E_BG, E_BA, E_BB = 0, 3, 6, 9, 12, 15
N_E = 16
# history rows
H_T, H_P, H_V = 0, 1, 4
N_H = 7
# noise vector of predict: gyro, accel, gyro bias, accel bias, baro offset
N_NOISE = 5

G_M_S2 = 9.80665


@kernel
def rotation(x):
    """``R(q)``: body FRD -> NED, from ``x[0:4]``."""
    qw, qx, qy, qz = x[0], x[1], x[2], x[3]
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - 2.0 * (qy * qy + qz * qz)
    R[0, 1] = 2.0 * (qx * qy - qw * qz)
    R[0, 2] = 2.0 * (qx * qz + qw * qy)
    R[1, 0] = 2.0 * (qx * qy + qw * qz)
    R[1, 1] = 1.0 - 2.0 * (qx * qx + qz * qz)
    R[1, 2] = 2.0 * (qy * qz - qw * qx)
    R[2, 0] = 2.0 * (qx * qz - qw * qy)
    R[2, 1] = 2.0 * (qy * qz + qw * qx)
    R[2, 2] = 1.0 - 2.0 * (qx * qx + qy * qy)
    return R


@kernel
def skew(a0, a1, a2):
    """``[a]x``: ``skew(a) @ b == cross(a, b)``."""
    return np.array(((0.0, -a2, a1), (a2, 0.0, -a0), (-a1, a0, 0.0)))


@kernel
def rotate_quaternion(x, r0, r1, r2):
    """``q <- q * exp(r / 2)`` for a body-axes rotation vector ``r``, normalised."""
    angle = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if angle > 1e-9:
        s = math.sin(0.5 * angle) / angle
        c = math.cos(0.5 * angle)
    else:
        s = 0.5
        c = 1.0 - angle * angle / 8.0
    dw, dx, dy, dz = c, s * r0, s * r1, s * r2
    qw, qx, qy, qz = x[0], x[1], x[2], x[3]
    nw = qw * dw - qx * dx - qy * dy - qz * dz
    nx = qw * dx + qx * dw + qy * dz - qz * dy
    ny = qw * dy - qx * dz + qy * dw + qz * dx
    nz = qw * dz + qx * dy - qy * dx + qz * dw
    n = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    x[0], x[1], x[2], x[3] = nw * n, nx * n, ny * n, nz * n


@kernel
def predict(x, P, F, T, wx, wy, wz, fx, fy, fz, dt, noise, hist, k, t):
    """Propagate the nominal state with the IMU sample (gyro ``w``, specific force ``f``,
    body FRD) over ``dt``, the covariance with ``F P F^T + Q`` (``T`` is scratch), and
    store the result in history row ``k`` at time ``t``."""
    w0, w1, w2 = wx - x[10], wy - x[11], wz - x[12]
    f0, f1, f2 = fx - x[13], fy - x[14], fz - x[15]
    R = rotation(x)
    for i in range(3):
        a = R[i, 0] * f0 + R[i, 1] * f1 + R[i, 2] * f2 + (G_M_S2 if i == 2 else 0.0)
        x[7 + i] += x[4 + i] * dt + 0.5 * dt * dt * a
        x[4 + i] += a * dt
    rotate_quaternion(x, w0 * dt, w1 * dt, w2 * dt)
    # The error-state transition F = I + A dt, first order (Sola 2017, local angular
    # error): dtheta' = (I - [w dt]x) dtheta - dt dbg; dv' = dv - dt R [f]x dtheta - dt R dba;
    # dp' = dp + dt dv. Only the blocks that change are stored in F.
    W = skew(w0 * dt, w1 * dt, w2 * dt)
    Sf = skew(f0, f1, f2)
    for i in range(3):
        for j in range(3):
            F[i, j] = (1.0 if i == j else 0.0) - W[i, j]
            F[3 + i, j] = -dt * (R[i, 0] * Sf[0, j] + R[i, 1] * Sf[1, j] + R[i, 2] * Sf[2, j])
            F[3 + i, 12 + j] = -dt * R[i, j]
    # P' = F P F^T = F (F P)^T, P symmetric
    times_transition(F, dt, P, T)
    times_transition(F, dt, T.T, P)
    # process noise as PX4 EKF2: the variance added per step is (dt * noise)^2
    for i in range(3):
        P[i, i] += (dt * noise[0]) ** 2
        P[3 + i, 3 + i] += (dt * noise[1]) ** 2
        P[9 + i, 9 + i] += (dt * noise[2]) ** 2
        P[12 + i, 12 + i] += (dt * noise[3]) ** 2
    P[15, 15] += noise[4] * noise[4] * dt        # baro offset: a random walk (0: frozen)
    for i in range(N_E):                         # symmetric to rounding
        for j in range(i + 1, N_E):
            P[j, i] = P[i, j] = 0.5 * (P[i, j] + P[j, i])
    hist[k, 0] = t
    for i in range(3):
        hist[k, 1 + i] = x[7 + i]
        hist[k, 4 + i] = x[4 + i]


@kernel
def times_transition(F, dt, src, dst):
    """``dst = F @ src`` for the error-state transition, using its structure: attitude
    rows ``[I - [w dt]x, 0, 0, -dt I, 0, 0]``, velocity rows ``[-dt R [f]x, I, 0, 0, -dt R, 0]``,
    position rows ``[0, dt I, I, 0, 0, 0]``, identity below."""
    for j in range(N_E):
        for r in range(3):
            dst[r, j] = (F[r, 0] * src[0, j] + F[r, 1] * src[1, j] + F[r, 2] * src[2, j]
                         - dt * src[9 + r, j])
        for r in range(3, 6):
            dst[r, j] = (src[r, j] + F[r, 0] * src[0, j] + F[r, 1] * src[1, j]
                         + F[r, 2] * src[2, j] + F[r, 12] * src[12, j] + F[r, 13] * src[13, j]
                         + F[r, 14] * src[14, j])
        for r in range(6, 9):
            dst[r, j] = src[r, j] + dt * src[r - 3, j]
        for r in range(9, N_E):
            dst[r, j] = src[r, j]


@kernel
def inject(x, dx, hist, gyro_bias_limit, accel_bias_limit):
    """Add the error estimate ``dx`` to the nominal state; shift the history's position
    and velocity by the same correction, so that a later delayed measurement sees it."""
    rotate_quaternion(x, dx[0], dx[1], dx[2])
    for i in range(3, N_E):
        x[i + 1] += dx[i]
    for i in range(10, 13):
        x[i] = min(max(x[i], -gyro_bias_limit), gyro_bias_limit)
    for i in range(13, 16):
        x[i] = min(max(x[i], -accel_bias_limit), accel_bias_limit)
    for r in range(hist.shape[0]):
        for i in range(3):
            hist[r, 1 + i] += dx[6 + i]
            hist[r, 4 + i] += dx[3 + i]


@kernel
def fuse(x, P, H, innov, R, gate_sd, force, hist, gyro_bias_limit, accel_bias_limit):
    """One scalar measurement ``z = H dx + v``, ``var(v) = R``, innovation ``innov``.

    Returns ``(S, test_ratio)`` with ``S = H P H^T + R`` and ``test_ratio = innov^2 /
    (gate_sd^2 S)`` (PX4's). The state and covariance are updated, ``K = P H^T / S``,
    ``P -= K (P H^T)^T``, if ``test_ratio <= 1`` or ``force``.
    """
    PHt = np.zeros(N_E)
    for j in range(N_E):
        h = H[j]
        if h != 0.0:
            for i in range(N_E):
                PHt[i] += P[i, j] * h
    S = R
    for i in range(N_E):
        S += H[i] * PHt[i]
    test_ratio = innov * innov / (gate_sd * gate_sd * S)
    if test_ratio <= 1.0 or force:
        K = PHt / S
        for i in range(N_E):
            for j in range(N_E):
                P[i, j] -= K[i] * PHt[j]
            if P[i, i] < 0.0:
                P[i, i] = 0.0
        inject(x, K * innov, hist, gyro_bias_limit, accel_bias_limit)
    return S, test_ratio


@kernel
def heading_innovation(x, mx, my, mz, declination, H):
    """Magnetic heading: write the yaw Jacobian (w.r.t. the error state) into ``H`` and
    return ``(innovation, horizontal field squared)``.

    The body field is rotated into NED with the estimated attitude; its direction
    ``alpha`` should be the declination, so the innovation is ``declination - alpha``
    (PX4's heading fusion). Yaw ``psi = atan2(R10, R00)`` moves with an NED-frame
    rotation ``e`` by ``e_D - (R20 R00 e_N + R20 R10 e_E) / (R00^2 + R10^2)``, and
    ``e = R dtheta``.
    """
    R = rotation(x)
    n = R[0, 0] * mx + R[0, 1] * my + R[0, 2] * mz
    e = R[1, 0] * mx + R[1, 1] * my + R[1, 2] * mz
    innov = declination - math.atan2(e, n)
    innov = (innov + math.pi) % (2.0 * math.pi) - math.pi
    d = R[0, 0] * R[0, 0] + R[1, 0] * R[1, 0]
    H[:] = 0.0
    if d < 1e-6:                # pitch near +-90 deg: yaw undefined
        return 0.0, 0.0
    h0 = -R[2, 0] * R[0, 0] / d
    h1 = -R[2, 0] * R[1, 0] / d
    for j in range(3):
        H[j] = h0 * R[0, j] + h1 * R[1, j] + R[2, j]
    return innov, n * n + e * e


@kernel
def outputs(x, wx, wy, wz):
    """``[position (3), velocity (3), 3-2-1 Euler angles (3), gyro - bias (3)]``, one new
    array (the controller's VehicleState takes views of it)."""
    out = np.empty(12)
    out[0:3] = x[7:10]
    out[3:6] = x[4:7]
    qw, qx, qy, qz = x[0], x[1], x[2], x[3]
    out[6] = math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
    out[7] = math.asin(min(1.0, max(-1.0, 2.0 * (qw * qy - qx * qz))))
    out[8] = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    out[9], out[10], out[11] = wx - x[10], wy - x[11], wz - x[12]
    return out
