"""The value objects passed between the blocks are immutable."""

import numpy as np
import pytest

from autopilot.core import (ALL_LOOPS, AltitudeSetpoint, AttitudeSetpoint, ControlOutput, Loop,
                            LoopSignals, PositionRateSetpoint, PositionSetpoint, RateSetpoint,
                            SectorReport, Status, VehicleState, VelocitySetpoint)
from autopilot.core.messages import floats

V = (0.0, 0.0, 0.0)
MESSAGES = [
    VehicleState(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)),
    PositionSetpoint(np.zeros(3), 0.0),
    VelocitySetpoint(np.zeros(3), 0.0),
    PositionRateSetpoint(np.zeros(3), 0.0),
    AltitudeSetpoint(0.0, np.zeros(3)),
    AttitudeSetpoint(np.zeros(3), 0.0),
    RateSetpoint(np.zeros(3), 0.0),
    LoopSignals(V, V, V, V, V, V, V, V),
    ControlOutput(np.zeros(4), (False,) * 4, np.zeros(3), 0.0, np.zeros(3), np.zeros(3), np.zeros(3),
                  False, 0.0, np.zeros(3), LoopSignals(V, V, V, V, V, V, V, V), ALL_LOOPS),
    SectorReport(Loop.POSITION, 1.5, None, None, None, 0.0, None, Status.INSUFFICIENT_EXCITATION),
]


@pytest.mark.parametrize("message", MESSAGES, ids=lambda m: type(m).__name__)
def test_a_field_cannot_be_reassigned(message):
    name = type(message)._fields[0]
    with pytest.raises(AttributeError):
        setattr(message, name, None)


@pytest.mark.parametrize("vector", [np.array([1.0, -2.0, 3.5]), [1, -2, 3.5], (1.0, -2.0, 3.5),
                                    np.array([1, -2, 3.5], dtype=np.float32)])
def test_floats_reads_any_vector_as_python_floats(vector):
    got = floats(vector)
    assert got == [1.0, -2.0, 3.5] and all(type(v) is float for v in got)
