"""The lead compensator (tau s + 1)/(T s + 1), discretised with Tustin's method."""

import numpy as np
import pytest

from autopilot.core.lead import LeadCompensator


@pytest.mark.parametrize("tau,Ts", [(0.1, 0.02), (0.05, 0.01)])
def test_discrete_lead_matches_the_continuous_response_below_nyquist(tau, Ts):
    T = tau / 4
    lead = LeadCompensator(tau, T, Ts)
    nyquist = np.pi / Ts
    w = np.linspace(0.01, 0.25, 40) * nyquist
    continuous = (1j * w * tau + 1) / (1j * w * T + 1)
    discrete = lead.frequency_response(w, Ts)
    # Tustin maps s to 2/Ts tan(w Ts/2): exact at DC, close well below Nyquist
    np.testing.assert_allclose(np.abs(discrete), np.abs(continuous), rtol=0.03)
    np.testing.assert_allclose(np.angle(discrete), np.angle(continuous), atol=np.radians(3))
    warped = 2 / Ts * np.tan(w * Ts / 2)
    np.testing.assert_allclose(discrete, (1j * warped * tau + 1) / (1j * warped * T + 1), rtol=1e-9)


def test_lead_has_unit_dc_gain_and_a_steady_reset():
    lead = LeadCompensator(0.1, 0.025, 0.02)
    lead.reset(4.5)
    out = [lead.update([4.5] * 4) for _ in range(10)]
    np.testing.assert_allclose(out[-1], 4.5)
    np.testing.assert_allclose(out[0], 4.5)        # no transient after a steady reset


def test_lead_step_response_jumps_by_tau_over_T_then_decays_to_one():
    lead = LeadCompensator(0.1, 0.025, 0.001)
    y = np.array([lead.update([1.0] * 4)[0] for _ in range(1000)])
    assert y[0] == pytest.approx(4.0, rel=0.05)    # high-frequency gain tau/T
    assert y[-1] == pytest.approx(1.0, abs=1e-6)


def test_lead_requires_T_below_tau():
    with pytest.raises(ValueError, match="T < tau"):
        LeadCompensator(0.1, 0.1, 0.02)


@pytest.mark.parametrize("tau_s, T_s, Ts_s", [(0.1, 0.02, 0.02), (0.05, 0.01, 0.01), (0.3, 0.05, 0.005)])
def test_the_tustin_coefficients_are_scipys(tau_s, T_s, Ts_s):
    """The lead's b0, b1, a1 written out equal scipy.signal.cont2discrete's bilinear
    (tau s + 1)/(T s + 1)."""
    from scipy.signal import cont2discrete

    num, den, _ = cont2discrete(([tau_s, 1.0], [T_s, 1.0]), Ts_s, method="bilinear")
    num = np.ravel(num)
    lead = LeadCompensator(tau_s, T_s, Ts_s)
    np.testing.assert_allclose([lead.b0, lead.b1, lead.a1], [num[0] / den[0], num[1] / den[0], den[1] / den[0]],
                               rtol=1e-14, atol=1e-15)
