"""Value objects passed between the blocks of the control law.

SI units; frames in the field names: ``ned`` is the inertial North-East-Down
frame, ``frd`` the body frame (x forward, y right, z down). Euler angles are
3-2-1 (roll phi, pitch theta, yaw psi). See docs/control-law.md.

Vectors: the inputs (:class:`VehicleState`, the setpoints) take any 3-sequence
of floats (callers pass numpy arrays); the blocks work on tuples of Python
floats and :class:`LoopSignals` carries them as such; :class:`ControlOutput`'s
vectors are numpy float arrays. Every vector is treated as read-only.

The messages are ``typing.NamedTuple`` classes: immutable, and the cheapest of
the immutable forms to build (they are built every control step; a frozen
slots dataclass costs two to four times as much, see docs/control-law.md).
Being tuples, they also unpack and index; nothing relies on that.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

Vector = Sequence[float]                    # an input vector
Vector3 = tuple[float, float, float]        # a block's result

_F64 = np.dtype(float)


def floats(vector) -> list[float]:
    """A 1-D vector as a list of Python floats (``tolist`` for a float array, the usual case)."""
    if type(vector) is np.ndarray and vector.dtype is _F64:
        return vector.tolist()
    return np.asarray(vector, dtype=float).tolist()


class VehicleState(NamedTuple):
    """What the controller measures each sample."""

    zeta_ned_m: Vector          # position zeta
    v_I_ned_m_s: Vector         # inertial velocity v_I
    eta_rad: Vector             # [phi, theta, psi]
    w_frd_rad_s: Vector         # body angular rate w = [p, q, r]


class PositionSetpoint(NamedTuple):
    """The raw position and yaw setpoint zeta_s, psi_s (before conditioning)."""

    zeta_s_ned_m: Vector
    psi_s_rad: float


class VelocitySetpoint(NamedTuple):
    """A velocity demand v_d fed straight to the inertial velocity loop.

    The position loop is bypassed (three loops run); the yaw setpoint still goes
    through the yaw filter. The demand's norm is limited to the airframe's ``v_max_m_s``.
    """

    v_d_ned_m_s: Vector
    psi_s_rad: float


class PositionRateSetpoint(NamedTuple):
    """The position setpoint moved at a velocity (Position mode's sticks).

    Each step the rate limiter's intermediate point moves by zeta_s_dot Ts, its norm at
    most the step's speed limit; the setpoint filter and the position loop follow as for
    a :class:`PositionSetpoint` (all four loops). Zero holds the position where the
    intermediate point is.
    """

    zeta_s_dot_ned_m_s: Vector
    psi_s_rad: float


class AltitudeSetpoint(NamedTuple):
    """A vertical velocity demand with roll and pitch setpoints (Altitude mode).

    The down component of the velocity loop and the attitude loop run; phi_s and
    theta_s go through sigma_c, psi_s through the yaw filter. The demand is limited to
    the airframe's ``v_max_m_s``.
    """

    v_d_down_m_s: float
    eta_s_rad: Vector           # [phi_s, theta_s, psi_s]


class AttitudeSetpoint(NamedTuple):
    """Roll, pitch and yaw setpoints and the collective thrust: the attitude loop on its
    own (Stabilized mode, SET_ATTITUDE_TARGET). phi_s and theta_s go through sigma_c,
    psi_s through the yaw filter; T_c is used as given (at least 0)."""

    eta_s_rad: Vector           # [phi_s, theta_s, psi_s]
    T_c_N: float


class RateSetpoint(NamedTuple):
    """Body rates and the collective thrust: the angular momentum loop on its own,
    Gamma_c = k_yw (y_w,set - y_w) with y_w,set = I_b w_s (SET_ATTITUDE_TARGET rates)."""

    w_s_frd_rad_s: Vector
    T_c_N: float


class LoopSignals(NamedTuple):
    """The plant input x and plant output y of the four loops of Table II, as
    tuples of floats (their consumer is the sector monitor).

    ``y`` is the raw measurement; the sector monitor measures it relative to
    its value when the monitor (re)starts, as eq. 18 requires y(0) = 0. The
    attitude output carries a continuous (unwrapped) yaw. A loop the step did not
    close (``ControlOutput.closed_loops``) has x = 0.
    """

    x_yw: Vector        # Gamma_c = k_yw (k_eta e_eta - y_w), N m
    y_yw: Vector        # y_w = I_b w, kg m^2/s
    x_eta: Vector       # k_eta e_eta, N m s
    y_eta: Vector       # eta (yaw unwrapped), rad
    x_vI: Vector        # k_vI e_v, N
    y_vI: Vector        # v_I, m/s
    x_zeta: Vector      # k_zeta e_zeta, m/s
    y_zeta: Vector      # zeta, m


class ControlOutput(NamedTuple):
    """Everything one control step produces."""

    thrust_cmd_N: np.ndarray        # T_c,i after the lead compensator and sigma, rotors 1..4
    saturated: tuple[bool, bool, bool, bool]   # which rotors sigma clipped
    zeta_d_ned_m: np.ndarray        # conditioned position setpoint
    psi_d_rad: float                # conditioned yaw setpoint, wrapped to [-pi, pi]
    v_d_ned_m_s: np.ndarray         # velocity demand
    f_Ic_ned_N: np.ndarray          # commanded inertial force
    eta_set_rad: np.ndarray         # [phi_set, theta_set, psi_d] after sigma_c
    tilt_limited: bool              # sigma_c clipped phi_set or theta_set
    T_c_N: float                    # collective thrust command
    Gamma_c_frd_Nm: np.ndarray      # commanded body torque
    signals: LoopSignals
    closed_loops: frozenset         # the loops (stability.Loop) this step closed
