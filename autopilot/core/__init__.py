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
    ControlOutput,
    LoopSignals,
    PositionSetpoint,
    VehicleState,
    VelocitySetpoint,
)
from .stability import Loop, SectorEstimate, SectorReport, StabilityMonitor, Status, corollary1

__all__ = [
    "ControlOutput",
    "ControllerConfig",
    "FlightController",
    "Loop",
    "LoopSignals",
    "PositionSetpoint",
    "SectorEstimate",
    "SectorReport",
    "StabilityMonitor",
    "Status",
    "VehicleState",
    "VelocitySetpoint",
    "corollary1",
]
