"""The vehicle state: named fields, the flat vector the integrator works on, and its layout.

Conventions (see docs/control-law.md, "Frames")
-----------------------------------------------
- position and velocity: inertial NED, m and m/s; ``down < 0`` is above the ground.
- attitude: unit quaternion ``q = [w, x, y, z]`` of the body frame FRD with respect
  to NED, the PX4 / HIL_STATE_QUATERNION convention: ``v_ned = R(q) v_frd``, so
  ``R(q)`` is the paper's ``R(eta)^T`` and ``[1, 0, 0, 0]`` is level, facing north.
  The quaternion replaces eq. (10) ``eta_dot = J(eta) w``, which is singular at
  pitch = +-pi/2; the paper's 3-2-1 Euler angles ``eta = [roll, pitch, yaw]`` are
  derived outputs (:attr:`State.euler_rad`).
- body rates: ``w`` in FRD, rad/s.
- rotor thrusts ``T_1..T_4`` in N, rotor order of eq. (14): 1 front, 2 right,
  3 back, 4 left.

The flat vector is ``[p_ned(3), v_ned(3), q_wxyz(4), w_frd(3), T(4)]``; use the
slices (``POSITION`` ...) or the scalar indices (``PD``, ``QW``, ...), never
literal numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .attitude import euler_from_quaternion

__all__ = ["State", "POSITION", "VELOCITY", "QUATERNION", "BODY_RATE", "THRUST", "N_X",
           "PN", "PE", "PD", "VN", "VE", "VD", "QW", "QX", "QY", "QZ", "WX", "WY", "WZ",
           "T1", "N_ROTORS"]

N_ROTORS = 4

PN, PE, PD = 0, 1, 2
VN, VE, VD = 3, 4, 5
QW, QX, QY, QZ = 6, 7, 8, 9
WX, WY, WZ = 10, 11, 12
T1 = 13                      # thrust of rotor i (1-based) is at T1 + i - 1
N_X = T1 + N_ROTORS

POSITION = slice(PN, PD + 1)
VELOCITY = slice(VN, VD + 1)
QUATERNION = slice(QW, QZ + 1)
BODY_RATE = slice(WX, WZ + 1)
THRUST = slice(T1, T1 + N_ROTORS)


@dataclass(frozen=True, slots=True)
class State:
    """The exact simulator state.

    Attributes
    ----------
    position_ned_m, velocity_ned_m_s : tuple of 3 floats
        Inertial position and velocity, NED.
    quaternion_wxyz : tuple of 4 floats
        Attitude of body FRD w.r.t. NED, unit norm, ``v_ned = R(q) v_frd``.
    body_rate_frd_rad_s : tuple of 3 floats
        Body angular rate w.
    thrust_N : tuple of 4 floats
        Rotor thrusts T_1..T_4 (the rotor-lag states of eq. 17).
    landed : bool
        True while the vehicle rests on the ground (position and attitude held).
    """

    position_ned_m: tuple[float, float, float]
    velocity_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quaternion_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    body_rate_frd_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    thrust_N: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    landed: bool = False

    @property
    def euler_rad(self) -> tuple[float, float, float]:
        """3-2-1 Euler angles (roll, pitch, yaw), rad, derived from the quaternion."""
        return euler_from_quaternion(*self.quaternion_wxyz)

    def pack(self) -> np.ndarray:
        """The flat float64 state vector (length ``N_X``)."""
        x = np.empty(N_X)
        x[POSITION] = self.position_ned_m
        x[VELOCITY] = self.velocity_ned_m_s
        x[QUATERNION] = self.quaternion_wxyz
        x[BODY_RATE] = self.body_rate_frd_rad_s
        x[THRUST] = self.thrust_N
        return x

    @classmethod
    def unpack(cls, x, landed: bool = False) -> "State":
        """The state held in a flat vector ``x`` (any sequence of ``N_X`` floats)."""
        if len(x) != N_X:
            raise ValueError(f"a state vector has {N_X} elements, got {len(x)}")
        v = [float(e) for e in x]
        return cls(position_ned_m=tuple(v[POSITION]), velocity_ned_m_s=tuple(v[VELOCITY]),
                   quaternion_wxyz=tuple(v[QUATERNION]), body_rate_frd_rad_s=tuple(v[BODY_RATE]),
                   thrust_N=tuple(v[THRUST]), landed=bool(landed))
