"""The raw signal accessors give the numbers of measure() and truth()."""

import pytest

from sim import Measurement, Simulator, parse_effects


@pytest.mark.parametrize("effects", ["none", "all"])
def test_raw_signals_are_the_measurements(effects):
    sim = Simulator("starmac", effects=parse_effects(effects), seed=2, start_hovering=True,
                    initial_position_ned_m=(0.0, 0.0, -2.0))
    for _ in range(30):
        sim.advance([4.4, 4.6, 4.4, 4.5], 0.02)
        for raw, m in ((sim.measured_signals(), sim.measure()), (sim.true_signals(), sim.truth())):
            assert Measurement.from_signals(sim.time_s, *raw) == m
    if effects == "all":
        assert sim.measured_signals()[0] != sim.true_signals()[0]
