"""State layout, attitude conventions, and the plant equations against docs/control-law.md."""

from __future__ import annotations

import math

import numpy as np
import pytest

from airframes import G_M_S2
from sim import State, derivative
from sim._jit import to_list, vector
from sim.attitude import body_to_ned, euler_from_quaternion, ned_to_body, quaternion_from_euler
from sim.params import N_U, U_CMD, make_params
from sim.state import BODY_RATE, N_X, POSITION, QUATERNION, THRUST, VELOCITY
from sim.wind import Wind

EULER_CASES = [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0), (-1.2, 0.7, -2.9), (2.5, -1.3, 3.0)]


def test_pack_unpack_round_trip_uses_the_named_slices():
    s = State(position_ned_m=(1.0, 2.0, -3.0), velocity_ned_m_s=(4.0, 5.0, 6.0),
              quaternion_wxyz=(0.5, 0.5, 0.5, 0.5), body_rate_frd_rad_s=(7.0, 8.0, 9.0),
              thrust_N=(1.0, 1.5, 2.0, 2.5), landed=True)
    x = s.pack()
    assert x.shape == (N_X,)
    assert tuple(x[POSITION]) == s.position_ned_m and tuple(x[VELOCITY]) == s.velocity_ned_m_s
    assert tuple(x[QUATERNION]) == s.quaternion_wxyz
    assert tuple(x[BODY_RATE]) == s.body_rate_frd_rad_s and tuple(x[THRUST]) == s.thrust_N
    assert State.unpack(x, landed=True) == s
    with pytest.raises(ValueError, match="17"):
        State.unpack(x[:-1])


@pytest.mark.parametrize("euler", EULER_CASES)
def test_euler_quaternion_round_trip(euler):
    q = quaternion_from_euler(*euler)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-14)
    assert np.allclose(euler_from_quaternion(*q), euler, atol=1e-12)


@pytest.mark.parametrize("euler", EULER_CASES)
def test_quaternion_rotation_is_the_transpose_of_the_papers_R_eta(euler):
    """GIVEN eta WHEN rotating body -> NED with q(eta) THEN it equals R(eta)^T of eq. (11)."""
    phi, theta, psi = euler
    c, s = math.cos, math.sin
    R_eta = np.array([  # eq. (11): inertial -> body, 3-2-1
        [c(theta) * c(psi), c(theta) * s(psi), -s(theta)],
        [s(phi) * s(theta) * c(psi) - c(phi) * s(psi), s(phi) * s(theta) * s(psi) + c(phi) * c(psi),
         s(phi) * c(theta)],
        [c(phi) * s(theta) * c(psi) + s(phi) * s(psi), c(phi) * s(theta) * s(psi) - s(phi) * c(psi),
         c(phi) * c(theta)]])
    q = quaternion_from_euler(*euler)
    v_b = np.array([0.3, -1.1, 2.0])
    assert np.allclose(body_to_ned(*q, *v_b), R_eta.T @ v_b, atol=1e-12)
    assert np.allclose(ned_to_body(*q, *v_b), R_eta @ v_b, atol=1e-12)


def _xdot(airframe, state: State, cmd=(0.0,) * 4, effects=frozenset(), wind=(0.0, 0.0, 0.0)):
    p = make_params(airframe, effects, Wind(), 1e-3)
    u = [0.0] * N_U
    u[U_CMD:U_CMD + 4] = cmd
    u[U_CMD + 4:U_CMD + 7] = wind
    return np.array(to_list(derivative(0.0, vector(state.pack()), vector(u), p)))


@pytest.mark.parametrize("euler", EULER_CASES[:3])
def test_quaternion_kinematics_match_eta_dot_J_eta_w(airframe, euler):
    """Eq. (10)/(12): the Euler rates implied by q_dot equal J(eta) w."""
    w = np.array([0.4, -0.7, 1.3])
    q = np.array(quaternion_from_euler(*euler))
    q_dot = _xdot(airframe, State((0, 0, -5.0), quaternion_wxyz=tuple(q),
                                  body_rate_frd_rad_s=tuple(w)))[QUATERNION]
    h = 1e-6
    eta_dot = (np.array(euler_from_quaternion(*(q + h * q_dot)))
               - np.array(euler_from_quaternion(*(q - h * q_dot)))) / (2 * h)
    phi, theta = euler[0], euler[1]
    J = np.array([[1, math.sin(phi) * math.tan(theta), math.cos(phi) * math.tan(theta)],
                  [0, math.cos(phi), -math.sin(phi)],
                  [0, math.sin(phi) / math.cos(theta), math.cos(phi) / math.cos(theta)]])
    assert np.allclose(eta_dot, J @ w, atol=1e-7)


@pytest.mark.parametrize("effects", [frozenset(), frozenset({"flapping", "drag"})])
def test_rotor_thrusts_give_the_torques_and_thrust_of_eq14(airframe, effects):
    """GIVEN level, at rest, rotor thrusts 1..4 WHEN differentiating THEN I_b w_dot is
    (delta(T4-T2), delta(T1-T3), Kt(-T1+T2-T3+T4)) and v_dot_D = g - T/m (aero
    effects are zero at zero airspeed)."""
    T = (1.0, 1.5, 2.0, 3.0)
    xdot = _xdot(airframe, State((0, 0, -5.0), thrust_N=T), cmd=T, effects=effects)
    ph = airframe.physical
    gamma = (ph.delta_m * (T[3] - T[1]), ph.delta_m * (T[0] - T[2]),
             ph.Kt_m * (-T[0] + T[1] - T[2] + T[3]))
    assert np.allclose(np.array(ph.I_b_kg_m2) * xdot[BODY_RATE], gamma, rtol=1e-12, atol=1e-15)
    assert np.allclose(xdot[VELOCITY], (0.0, 0.0, G_M_S2 - sum(T) / ph.m_kg), atol=1e-12)
    assert np.all(xdot[THRUST] == 0.0)


def test_gyroscopic_term_of_eq9(starmac):
    """I_b w_dot = -w x (I_b w) with no torque."""
    w = np.array([1.0, -2.0, 0.5])
    xdot = _xdot(starmac, State((0, 0, -5.0), body_rate_frd_rad_s=tuple(w)))
    I = np.array(starmac.physical.I_b_kg_m2)
    assert np.allclose(I * xdot[BODY_RATE], -np.cross(w, I * w), rtol=1e-12)
