"""Quaternion attitude of body FRD w.r.t. NED: rotations and 3-2-1 Euler angles.

``q = [w, x, y, z]`` with ``v_ned = R(q) v_frd`` (Hamilton product, PX4's
convention). ``R(q)`` equals the transpose of the paper's ``R(eta)`` of eq. (11).
All functions are scalar kernel functions (see :mod:`sim._jit`).
"""

from __future__ import annotations

import math

from ._jit import kernel

__all__ = ["body_to_ned", "ned_to_body", "euler_from_quaternion", "quaternion_from_euler"]


@kernel
def body_to_ned(qw, qx, qy, qz, x, y, z):
    """``R(q) [x, y, z]``: a body FRD vector in NED coordinates."""
    return ((1.0 - 2.0 * (qy * qy + qz * qz)) * x + 2.0 * (qx * qy - qw * qz) * y
            + 2.0 * (qx * qz + qw * qy) * z,
            2.0 * (qx * qy + qw * qz) * x + (1.0 - 2.0 * (qx * qx + qz * qz)) * y
            + 2.0 * (qy * qz - qw * qx) * z,
            2.0 * (qx * qz - qw * qy) * x + 2.0 * (qy * qz + qw * qx) * y
            + (1.0 - 2.0 * (qx * qx + qy * qy)) * z)


@kernel
def ned_to_body(qw, qx, qy, qz, n, e, d):
    """``R(q)^T [n, e, d]``: an NED vector in body FRD coordinates."""
    return ((1.0 - 2.0 * (qy * qy + qz * qz)) * n + 2.0 * (qx * qy + qw * qz) * e
            + 2.0 * (qx * qz - qw * qy) * d,
            2.0 * (qx * qy - qw * qz) * n + (1.0 - 2.0 * (qx * qx + qz * qz)) * e
            + 2.0 * (qy * qz + qw * qx) * d,
            2.0 * (qx * qz + qw * qy) * n + 2.0 * (qy * qz - qw * qx) * e
            + (1.0 - 2.0 * (qx * qx + qy * qy)) * d)


@kernel
def euler_from_quaternion(qw, qx, qy, qz):
    """3-2-1 (ZYX) Euler angles ``(roll, pitch, yaw)`` in rad; yaw in [-pi, pi]."""
    roll = math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
    s = 2.0 * (qw * qy - qx * qz)
    pitch = math.asin(min(1.0, max(-1.0, s)))
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return roll, pitch, yaw


@kernel
def quaternion_from_euler(roll, pitch, yaw):
    """The unit quaternion ``(w, x, y, z)`` of 3-2-1 Euler angles (rad)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)
