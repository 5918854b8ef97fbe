"""What the simulator reports: :class:`Measurement` and :class:`Imu`, and the signal vector.

A measurement is built from the signal vector ``y`` of :func:`observe_into`:
``[position NED (3), velocity NED (3), euler (3), body rate FRD (3),
specific force FRD (3), quaternion (4)]``. The digital effects (:mod:`sim.digital`)
act on the first ``N_SIGNALS`` elements; the quaternion follows the Euler angles.
"""

from __future__ import annotations

from dataclasses import dataclass

from ._jit import kernel, zeros
from .attitude import euler_from_quaternion
from .dynamics import specific_force
from .params import C_HELD, N_U, P_WIND_N, U_CMD, U_WIND_N
from .state import N_ROTORS, PN, QW, QX, QY, QZ, VN, WX

__all__ = ["Measurement", "Imu", "observe_into", "N_Y", "N_SIGNALS", "Y_POSITION", "Y_VELOCITY",
           "Y_EULER", "Y_BODY_RATE", "Y_SPECIFIC_FORCE", "Y_QUATERNION"]

YP, YV, YE, YW, YF, YQ = 0, 3, 6, 9, 12, 15
N_SIGNALS = YQ          # the measured signals; the quaternion is derived from the Euler angles
N_Y = YQ + 4
Y_POSITION = slice(YP, YP + 3)
Y_VELOCITY = slice(YV, YV + 3)
Y_EULER = slice(YE, YE + 3)
Y_BODY_RATE = slice(YW, YW + 3)
Y_SPECIFIC_FORCE = slice(YF, YF + 3)
Y_QUATERNION = slice(YQ, YQ + 4)


@kernel
def observe_into(t, x, cmd, gust, p, landed, y):
    """Write the exact signal vector of the state ``x`` into ``y[:N_Y]``, with the
    held thrust commands of ``cmd`` and the wind ``mean + gust`` (as in
    :func:`sim.physics.run_physics`)."""
    u = zeros(N_U)
    for i in range(N_ROTORS):
        u[U_CMD + i] = cmd[C_HELD + i]
    for i in range(3):
        u[U_WIND_N + i] = p[P_WIND_N + i] + gust[i]
    for i in range(3):
        y[YP + i] = x[PN + i]
        y[YV + i] = x[VN + i]
        y[YW + i] = x[WX + i]
    for i in range(4):
        y[YQ + i] = x[QW + i]
    y[YE], y[YE + 1], y[YE + 2] = euler_from_quaternion(x[QW], x[QX], x[QY], x[QZ])
    y[YF], y[YF + 1], y[YF + 2] = specific_force(t, x, u, p, landed)


@dataclass(frozen=True, slots=True)
class Measurement:
    """One sample of the vehicle as the autopilot would see it.

    Attributes
    ----------
    time_s : float
        Simulation time at which the sample is delivered (with the ``delay``
        effect, the content is older than this).
    position_ned_m, velocity_ned_m_s : tuple of 3 floats
    euler_rad : tuple of 3 floats
        3-2-1 Euler angles (roll, pitch, yaw), roll and yaw in [-pi, pi].
    body_rate_frd_rad_s : tuple of 3 floats
        Gyro.
    landed : bool
        Ground contact (never corrupted by the digital effects).
    quaternion_wxyz : tuple of 4 floats
        Attitude of body FRD w.r.t. NED; consistent with ``euler_rad``.
    specific_force_frd_m_s2 : tuple of 3 floats
        Accelerometer: ``R^T (a - g e_D)``; about ``(0, 0, -g)`` at rest.
    """

    time_s: float
    position_ned_m: tuple[float, float, float]
    velocity_ned_m_s: tuple[float, float, float]
    euler_rad: tuple[float, float, float]
    body_rate_frd_rad_s: tuple[float, float, float]
    landed: bool
    quaternion_wxyz: tuple[float, float, float, float]
    specific_force_frd_m_s2: tuple[float, float, float]

    @classmethod
    def from_signals(cls, time_s: float, y: list[float], landed: bool) -> "Measurement":
        """Wrap a signal vector ``y`` (a list of ``N_Y`` floats)."""
        return cls(time_s, tuple(y[Y_POSITION]), tuple(y[Y_VELOCITY]), tuple(y[Y_EULER]),
                   tuple(y[Y_BODY_RATE]), landed, tuple(y[Y_QUATERNION]),
                   tuple(y[Y_SPECIFIC_FORCE]))


@dataclass(frozen=True, slots=True)
class Imu:
    """The inertial sensors (what HIL_SENSOR carries): accelerometer and gyro, body FRD."""

    time_s: float
    specific_force_frd_m_s2: tuple[float, float, float]
    body_rate_frd_rad_s: tuple[float, float, float]
