"""The float forms of the blocks (the controller's hot path) agree with the array forms."""

import math

import numpy as np
import pytest

from autopilot.core.attitude import (attitude_error, attitude_error_xyz, attitude_torque,
                                     attitude_torque_xyz)
from autopilot.core.inertial import (force_to_attitude, force_to_attitude_xyz, position_to_velocity,
                                     position_to_velocity_xyz, velocity_to_force,
                                     velocity_to_force_xyz)
from autopilot.core.lead import LeadCompensator
from autopilot.core.limits import sigma, sigma_list
from autopilot.core.mixer import Mixer

NAN = math.nan


def vectors(n=200, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.normal(scale=3.0, size=3) for _ in range(n)]


def test_inertial_loop():
    for a, b in zip(vectors(), vectors(seed=1)):
        e, v = position_to_velocity(a, b, 1.3)
        e2, v2 = position_to_velocity_xyz(a.tolist(), b.tolist(), 1.3)
        assert e.tolist() == list(e2) and v.tolist() == list(v2)
        e, f = velocity_to_force(a, b, 2.1, 1.8, 9.81)
        e2, f2 = velocity_to_force_xyz(a.tolist(), b.tolist(), 2.1, 1.8, 9.81)
        assert e.tolist() == list(e2) and f.tolist() == list(f2)


@pytest.mark.parametrize("f", [(1.0, -2.0, -17.0), (40.0, 3.0, -17.0), (1.0, 1.0, 5.0),
                               (NAN, 0.0, -17.0), (0.0, 0.0, NAN)])
@pytest.mark.parametrize("eta", [(0.1, -0.2, 2.5), (1.2, 0.3, -3.0), (NAN, 0.0, 0.0)])
def test_force_to_attitude(f, eta):
    want = force_to_attitude(np.array(f), np.array(eta), math.pi / 4, 17.9)
    got = force_to_attitude_xyz(*f, *eta, math.pi / 4, 17.9)
    np.testing.assert_array_equal(got, want)          # NaN where the original gives NaN


def test_attitude_loop():
    for a, b in zip(vectors(), vectors(seed=2)):
        b[2] = 4.0 * b[2]                              # exercise the yaw wrap
        e = attitude_error(a.copy(), b)
        e2 = attitude_error_xyz(a.tolist(), b.tolist())
        assert e.tolist() == list(e2)
        x, g = attitude_torque(e, b, 10.4, 0.314)
        x2, g2 = attitude_torque_xyz(e2, b.tolist(), 10.4, 0.314)
        assert x.tolist() == list(x2) and g.tolist() == list(g2)


def test_mixer_keeps_nan_propagation_and_agrees():
    """To the last bits: numpy's product may use fused multiply-adds."""
    mixer = Mixer(0.3048, 0.47)
    for g in vectors():
        np.testing.assert_allclose(mixer.mix_floats(*g, 17.9), mixer.mix(g, 17.9), rtol=1e-12, atol=1e-12)
    assert all(math.isnan(t) for t in mixer.mix_floats(NAN, 0.0, 0.0, 17.9))


@pytest.mark.parametrize("thrust", [[-1.0, 2.0, 12.0, 9.8], [NAN, 0.0, -0.0, 9.9], [1.0, 2.0, 3.0]])
def test_sigma(thrust):
    want, want_sat = sigma(np.array(thrust), 9.8)
    got, got_sat = sigma_list(thrust, 9.8)
    np.testing.assert_array_equal(got, want)
    assert got_sat == want_sat


def test_lead_list_and_array_forms_agree():
    a, b = LeadCompensator(0.1, 0.025, 0.01), LeadCompensator(0.1, 0.025, 0.01)
    a.reset(4.0)
    b.reset(4.0)
    for u in vectors(50):
        u4 = np.append(u, 1.0) + 4.0
        assert a.update(u4).tolist() == b.update_list(u4.tolist())
    assert a.output.tolist() == b.output.tolist()
