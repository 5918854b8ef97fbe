"""The paper's control law as a pure library.

Nothing here opens a socket, reads a clock or configures logging: every block is
built with the sample time Ts (or takes dt) and is driven by its caller. The
MAVLink processes (``autopilot.mavlink``) and the in-process verification flight
wrap these blocks; the immutable value objects of :mod:`autopilot.core.messages`
are the seam between them. docs/control-law.md names the function behind each
block of the paper's Fig. 1, in the order a control step runs them.
"""

from .config import ControllerConfig
from .controller import FlightController
from .messages import (
    AltitudeSetpoint,
    AttitudeSetpoint,
    ControlOutput,
    LoopSignals,
    PositionRateSetpoint,
    PositionSetpoint,
    RateSetpoint,
    VehicleState,
    VelocitySetpoint,
)
from .stability import (ALL_LOOPS, Loop, SectorEstimate, SectorReport, StabilityMonitor, Status,
                        corollary1)

__all__ = [
    "ALL_LOOPS",
    "AltitudeSetpoint",
    "AttitudeSetpoint",
    "ControlOutput",
    "ControllerConfig",
    "FlightController",
    "Loop",
    "LoopSignals",
    "PositionRateSetpoint",
    "PositionSetpoint",
    "RateSetpoint",
    "SectorEstimate",
    "SectorReport",
    "StabilityMonitor",
    "Status",
    "VehicleState",
    "VelocitySetpoint",
    "corollary1",
]
