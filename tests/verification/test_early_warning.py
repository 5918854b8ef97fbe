"""The early-warning measurement of docs/failsafes.md, pinned: what the windowed sector
coefficient sees after a fault, against when the vehicle leaves its nominal path."""

import pytest

from sim import Simulator
from verification import early_warning as ew


@pytest.fixture(scope="module")
def hummingbird_nominal():
    return ew.fly("hummingbird", None)


def test_a_bad_gain_set_is_flagged_before_the_vehicle_leaves_its_path(hummingbird_nominal):
    row = ew.measure("hummingbird", "bad gains", hummingbird_nominal)
    loop, onset = row.warning_s[(10.0, 0.0)]
    assert loop == "attitude" and onset < 0.5
    assert row.departure_s[0.5] is not None and onset + ew.HOLD_S < row.departure_s[0.5]


def test_a_weak_motor_leaves_the_path_before_a_held_warning(hummingbird_nominal):
    row = ew.measure("hummingbird", "motor WRONG", hummingbird_nominal)
    loop, held = row.warning_s[(10.0, ew.HOLD_S)]
    assert loop == "position"
    assert row.departure_s[0.5] is not None and row.departure_s[0.5] < held


def test_the_nominal_flight_is_the_reference_and_the_gust_needs_the_wind_effect():
    with pytest.raises(ValueError, match="wind effect"):
        Simulator("hummingbird").set_mean_wind((1.0, 0.0, 0.0))
    nominal = ew.fly("hummingbird", None)
    assert nominal.diverged_s is None and ew.departure(nominal, nominal, 0.01) is None
