"""Inertial loop, eq. 16 (as corrected), collective thrust, attitude loop."""

import math

import numpy as np
import pytest

from autopilot.core.attitude import attitude_error, attitude_torque
from autopilot.core.inertial import force_to_attitude, position_to_velocity, velocity_to_force

from .rigid_body import rotation_body_to_ned

M, G = 1.8263, 9.81


@pytest.mark.parametrize("psi", np.linspace(-np.pi, np.pi, 13))
@pytest.mark.parametrize("f_h", [(1.0, 0.0), (0.0, 1.0), (-0.7, 0.4), (0.3, -2.0)])
def test_eq16_tilts_toward_the_commanded_horizontal_force_for_any_yaw(psi, f_h):
    f_Ic = np.array([f_h[0], f_h[1], -M * G])
    phi, theta, T_c, limited = force_to_attitude(f_Ic, np.array([0.0, 0.0, psi]), np.pi / 4, M * G)
    assert not limited
    thrust_dir_ned = -rotation_body_to_ned(phi, theta, psi)[:, 2]     # -R^T e_z
    horizontal = thrust_dir_ned[:2]
    wanted = np.array(f_h) / np.linalg.norm(f_h)
    cos_angle = horizontal @ wanted / np.linalg.norm(horizontal)
    assert cos_angle > 0.999
    # small-angle eq. 15: the horizontal thrust is close to the commanded force
    np.testing.assert_allclose(T_c * horizontal, f_h, rtol=0.05, atol=0.01)


def test_sigma_c_limits_a_large_horizontal_demand_and_reports_it():
    f_Ic = np.array([100.0, -100.0, -M * G])
    phi, theta, _, limited = force_to_attitude(f_Ic, np.zeros(3), np.pi / 4, M * G)
    assert limited
    assert abs(phi) == pytest.approx(np.pi / 4) and abs(theta) == pytest.approx(np.pi / 4)


def test_collective_thrust_compensates_the_measured_tilt_and_never_goes_negative():
    f_Ic = np.array([0.0, 0.0, -M * G])
    _, _, level, _ = force_to_attitude(f_Ic, np.zeros(3), np.pi / 4, M * G)
    assert level == pytest.approx(M * G)
    _, _, tilted, _ = force_to_attitude(f_Ic, np.array([0.3, 0.2, 0.0]), np.pi / 4, M * G)
    assert tilted == pytest.approx(M * G / (math.cos(0.3) * math.cos(0.2)))
    _, _, down, _ = force_to_attitude(np.array([0.0, 0.0, 5.0]), np.zeros(3), np.pi / 4, M * G)
    assert down == 0.0


def test_inertial_loop_is_fig6_with_gravity_compensation():
    v_d = position_to_velocity((1.0, 2.0, -1.0), (0.0, 0.0, -1.0), 1.5)
    assert v_d == (1.5, 3.0, 0.0)
    x_vI, f = velocity_to_force(v_d, (0.5, 0.0, 0.0), 2.0, M, G)
    assert x_vI == (2.0, 6.0, 0.0)
    assert f == (2.0, 6.0, -M * G)


def test_attitude_loop_wraps_the_yaw_error_and_uses_y_w():
    e = attitude_error((0.1, 0.0, math.radians(175)), (0.0, 0.2, math.radians(-175)))
    assert e == pytest.approx((0.1, -0.2, math.radians(-10)))
    x_eta, Gamma = attitude_torque((0.1, 0.0, 0.0), (0.0, 0.01, 0.0), 10.4, 0.314)
    assert x_eta == pytest.approx((0.0314, 0.0, 0.0))
    assert Gamma == pytest.approx(tuple(10.4 * (np.array(x_eta) - [0.0, 0.01, 0.0])))


def test_a_nan_demand_passes_sigma_c_and_gives_no_thrust():
    """sigma_c's comparisons let a NaN through, as min/max do; the floor of T_c at 0 takes it."""
    phi, theta, T_c, _ = force_to_attitude((math.nan, 0.0, -M * G), (0.0, 0.0, 0.0), math.pi / 4, M * G)
    assert math.isnan(phi) and math.isnan(theta)
    _, _, T_c, _ = force_to_attitude((0.0, 0.0, math.nan), (0.0, 0.0, 0.0), math.pi / 4, M * G)
    assert T_c == 0.0
