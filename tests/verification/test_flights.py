"""Closed-loop verification flights: autopilot.core against sim, in one process."""

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import Loop, Status
from autopilot.flights import load_flight
from sim import Simulator, parse_effects
from verification.run import run_verification, vehicle_state


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_paper_flight_without_effects_is_stable_and_satisfies_all_four_loops(name):
    result = run_verification(load_airframe(name), load_flight("paper"))
    assert result.stable
    assert result.sim_time_s == pytest.approx(201.0, abs=1e-6)
    assert all(r.status is Status.SATISFIED for r in result.reports), result.reports
    # it went where it was told: the last setpoint is (0, 0, -1)
    np.testing.assert_allclose(result.trace.zeta_ned_m[-1], [0.0, 0.0, -1.0], atol=0.05)
    assert max(np.array(result.trace.zeta_ned_m)[:, 0]) > 1.9     # it did visit north 2 m


@pytest.mark.parametrize("name,effects", [
    ("starmac", "all"),
    ("hummingbird", "flapping,drag,wind,noise,quantization,jitter"),   # all but delay, see below
])
def test_paper_flight_with_effects_is_stable(name, effects):
    result = run_verification(load_airframe(name), load_flight("paper"), effects=parse_effects(effects))
    assert result.stable
    assert result.sim_time_s == pytest.approx(201.0, abs=1e-6)
    # a PD law has a steady offset in wind: drag / (k_vI k_zeta), under 2 m for the default wind
    assert result.tracking()["final_m"] < 2.0


def test_a_one_sample_measurement_delay_destabilises_the_hummingbird_but_not_the_starmac():
    """k_yw Ts = 0.54 leaves the Hummingbird's inner loop about 30 degrees of phase for an
    extra 10 ms; the STARMAC's k_yw Ts = 0.21 leaves plenty (docs/verification.md)."""
    delay = parse_effects("delay")
    assert run_verification(load_airframe("starmac"), load_flight("paper"), effects=delay).stable
    assert not run_verification(load_airframe("hummingbird"), load_flight("paper"), effects=delay).stable


def test_hifreq_flight_violates_k_zeta_while_the_vehicle_stays_stable():
    result = run_verification(load_airframe("starmac"), load_flight("hifreq"))
    assert result.stable
    position = result.reports[Loop.POSITION]
    assert position.status is Status.VIOLATED, position
    assert position.margin > 1.0
    assert result.tracking()["max_m"] < 1.5        # it keeps following the circle
    # the inner loops still satisfy Corollary 1
    assert all(r.status is Status.SATISFIED for r in result.reports[:3])


def test_hifreq_keeps_the_well_damped_hummingbird_position_loop_inside_its_sector():
    """Its position loop has damping ratio 0.55 > 1/2: no setpoint frequency gives Re H > 1."""
    result = run_verification(load_airframe("hummingbird"), load_flight("hifreq"))
    assert result.stable
    assert result.reports[Loop.POSITION].status is Status.SATISFIED


def test_the_same_seed_gives_a_bit_identical_trajectory():
    af, flight, effects = load_airframe("hummingbird"), load_flight("hifreq"), parse_effects("all")
    runs = [run_verification(af, flight, effects=effects, seed=7) for _ in range(2)]
    a, b = (np.array(r.trace.zeta_ned_m) for r in runs)
    assert a.shape == b.shape and np.array_equal(a, b)
    other = run_verification(af, flight, effects=effects, seed=8)
    assert not np.array_equal(a, np.array(other.trace.zeta_ned_m))


def test_vehicle_state_reads_the_simulators_signal_layout():
    """The same numbers as the simulator's own Measurement, at a state where all differ."""
    sim = Simulator("starmac", initial_position_ned_m=(1.0, -2.0, -3.0), initial_yaw_rad=0.4,
                    start_hovering=True)
    sim.advance([3.9, 4.6, 4.1, 4.8], 0.3)                # unequal rotors: it moves and turns
    state, truth = vehicle_state(sim.true_signals()[0]), sim.truth()
    for got, want in ((state.zeta_ned_m, truth.position_ned_m), (state.v_I_ned_m_s, truth.velocity_ned_m_s),
                      (state.eta_rad, truth.euler_rad), (state.w_frd_rad_s, truth.body_rate_frd_rad_s)):
        assert np.all(np.abs(want) > 1e-6), truth
        np.testing.assert_array_equal(got, want)
