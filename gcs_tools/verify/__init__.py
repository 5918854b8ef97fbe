"""The in-process verification flight (`sectorpilot verify`).

Couples ``autopilot.core`` and ``sim`` in one process, lockstep by
construction, and reproduces the paper's Table II.
"""

from autopilot.flights import Flight, FlightError, load_flight
from .run import VerificationResult, run_verification

__all__ = ["Flight", "FlightError", "VerificationResult", "load_flight", "run_verification"]
