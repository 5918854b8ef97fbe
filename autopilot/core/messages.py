"""Value objects passed between the blocks of the control law.

SI units; frames in the field names: ``ned`` is the inertial North-East-Down
frame, ``frd`` the body frame (x forward, y right, z down). Euler angles are
3-2-1 (roll phi, pitch theta, yaw psi). Arrays are numpy float arrays and are
treated as read-only by every block.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, fields

import numpy as np


def _fast_init(cls):
    """Replace a frozen slots dataclass's ``__init__`` by one that stores each field
    through its slot descriptor.

    The generated ``__init__`` of a frozen dataclass calls ``object.__setattr__``
    once per field (about 0.25 us each on the reference VM); these messages are
    built every control step, so that is several microseconds a step. The
    replacement has the same signature and builds the same (still frozen)
    instance, at less than half the cost. Fields must have no defaults.
    """
    names = [f.name for f in fields(cls)]
    if any(f.default is not MISSING or f.default_factory is not MISSING for f in fields(cls)):
        raise TypeError(f"{cls.__name__}: _fast_init does not handle defaults")
    setters = {f"_set_{name}": getattr(cls, name).__set__ for name in names}
    body = "".join(f"    _set_{name}(self, {name})\n" for name in names)
    namespace = {}
    exec(f"def __init__(self, {', '.join(names)}):\n{body}", setters, namespace)
    init = namespace["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__module__ = cls.__module__
    cls.__init__ = init
    return cls


@_fast_init
@dataclass(frozen=True, slots=True)
class VehicleState:
    """What the controller measures each sample."""

    zeta_ned_m: np.ndarray          # position zeta
    v_I_ned_m_s: np.ndarray         # inertial velocity v_I
    eta_rad: np.ndarray             # [phi, theta, psi]
    w_frd_rad_s: np.ndarray         # body angular rate w = [p, q, r]


@_fast_init
@dataclass(frozen=True, slots=True)
class PositionSetpoint:
    """The raw position and yaw setpoint zeta_s, psi_s (before conditioning)."""

    zeta_s_ned_m: np.ndarray
    psi_s_rad: float


@_fast_init
@dataclass(frozen=True, slots=True)
class VelocitySetpoint:
    """A velocity demand v_d fed straight to the inertial velocity loop.

    The position loop is bypassed; the yaw setpoint still goes through the yaw
    filter. The demand's norm is limited to the airframe's ``v_max_m_s``.
    """

    v_d_ned_m_s: np.ndarray
    psi_s_rad: float


@_fast_init
@dataclass(frozen=True, slots=True)
class LoopSignals:
    """The plant input x and plant output y of the four loops of Table II.

    ``y`` is the raw measurement; the sector monitor measures it relative to
    its value when the monitor (re)starts, as eq. 18 requires y(0) = 0. The
    attitude output carries a continuous (unwrapped) yaw.
    """

    x_yw: np.ndarray        # Gamma_c = k_yw (k_eta e_eta - y_w), N m
    y_yw: np.ndarray        # y_w = I_b w, kg m^2/s
    x_eta: np.ndarray       # k_eta e_eta, N m s
    y_eta: np.ndarray       # eta (yaw unwrapped), rad
    x_vI: np.ndarray        # k_vI e_v, N
    y_vI: np.ndarray        # v_I, m/s
    x_zeta: np.ndarray      # k_zeta e_zeta, m/s
    y_zeta: np.ndarray      # zeta, m


@_fast_init
@dataclass(frozen=True, slots=True)
class ControlOutput:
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
