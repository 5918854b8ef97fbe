"""A plant other than the controller's model: the nominal controller flies a perturbed airframe."""

from dataclasses import replace

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.flights import Flight
from autopilot.params import ParamStore
from verification.run import run_verification

HOVER_NED_M = (0.0, 0.0, -5.0)
HOVER = Flight("hover", 25.0, HOVER_NED_M, 0.0, lambda t: (np.array(HOVER_NED_M), 0.0), "hold (0, 0, -5)")


def heavier(airframe, factor: float):
    return replace(airframe, physical=replace(airframe.physical, m_kg=airframe.physical.m_kg * factor))


def test_a_heavier_plant_under_the_nominal_controller_sags_by_the_pd_offset():
    """The controller's feed-forward m g is its model's: the PD law holds the missing
    (m_plant - m) g with a steady error e_zeta = (m_plant - m) g / (k_vI k_zeta), downwards."""
    nominal = load_airframe("hummingbird")
    plant = heavier(nominal, 1.2)
    result = run_verification(nominal, HOVER, plant=plant)
    assert result.stable and result.airframe is nominal and result.plant is plant
    c = nominal.control
    sag_m = (plant.physical.m_kg - nominal.physical.m_kg) * 9.81 / (c.k_vI * c.k_zeta)
    final = result.trace.zeta_ned_m[-1]
    assert final[2] - HOVER_NED_M[2] == pytest.approx(sag_m, rel=0.02)   # below the setpoint
    np.testing.assert_allclose(final[:2], 0.0, atol=1e-6)


def test_the_controller_tuned_for_the_plant_holds_its_setpoint():
    plant = heavier(load_airframe("hummingbird"), 1.2)
    result = run_verification(plant, HOVER)              # controller and plant both heavier
    assert result.plant is plant
    assert result.tracking()["final_m"] < 1e-3


def test_params_tune_the_controller_and_the_plant_defaults_to_the_airframe():
    """Giving ``plant=airframe`` is what the default does; ``params`` (not the plant) sets the gains."""
    nominal = load_airframe("hummingbird")
    default = run_verification(nominal, HOVER)
    explicit = run_verification(nominal, HOVER, params=ParamStore(nominal), plant=nominal)
    assert np.array_equal(np.array(default.trace.zeta_ned_m), np.array(explicit.trace.zeta_ned_m))
    softer = ParamStore(nominal)
    softer.set("POS_K_ZETA", 1.0)
    result = run_verification(nominal, HOVER, params=softer, plant=heavier(nominal, 1.2))
    c = nominal.control
    sag_m = 0.2 * nominal.physical.m_kg * 9.81 / (c.k_vI * 1.0)
    assert result.trace.zeta_ned_m[-1][2] - HOVER_NED_M[2] == pytest.approx(sag_m, rel=0.02)
