"""The JSON document of a verification flight (``sectorpilot verify --json``) and its names.

The names are shared with the figures (:mod:`verification.plotting`), the flight-log reader
and ``sectorpilot report``, which reads this document back. This module imports neither the
controller nor the simulator: the loops are indexed by their MAVLink enum value
(``SECTOR_LOOP``, which :class:`autopilot.core.Loop` carries); a status is written as its
:attr:`autopilot.core.Status.key`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from airframes import Airframe

if TYPE_CHECKING:
    from autopilot.core import SectorReport

    from .run import VerificationResult

LOOP_NAMES = ("angular_momentum", "attitude", "velocity", "position")
"""The four loops' keys in SECTOR_LOOP order (Table II; ``Loop`` indexes it)."""

LOOP_TITLES = {"angular_momentum": "angular momentum (k_yw)", "attitude": "attitude (k_eta)",
               "velocity": "inertial velocity (k_vI)", "position": "position (k_zeta)"}

PAPER_FIELDS = {"angular_momentum": "a_yw", "attitude": "a_eta", "velocity": "a_vI", "position": "a_zeta"}
"""The airframe's ``[paper]`` field holding each loop's published a (Table II)."""


def paper_a(airframe: Airframe, loop: int | str) -> float | None:
    """The paper's a of a loop (``Loop`` value or key), None if the airframe gives none."""
    return getattr(airframe.paper, PAPER_FIELDS[loop if isinstance(loop, str) else LOOP_NAMES[loop]])


def _loop_json(result: VerificationResult, r: SectorReport) -> dict:
    return {"k": r.k, "a": r.a, "a_paper": paper_a(result.airframe, r.loop), "bound": r.bound,
            "margin": r.margin, "a_windowed": r.a_windowed, "input_energy": r.input_energy,
            "status": r.status.key}


def to_json(result: VerificationResult) -> dict:
    """The document; ``estimation`` (None on the ground truth) is
    :meth:`~verification.run.VerificationResult.estimation_errors`: ``align_s``,
    ``takeoff_s``, per state (``position_ned_m``, ``velocity_ned_m_s``, ``euler_rad``) the
    ``rms`` and ``max`` absolute error per axis, the norms (``position_m``,
    ``velocity_m_s``: ``rms``, ``max``, ``horizontal_max``, ``vertical_max``) and the final
    ``gyro_bias_error_rad_s``, ``accel_bias_error_m_s2`` (estimate minus truth)."""
    return {
        "airframe": result.airframe.name,
        "flight": result.flight.name,
        "effects": sorted(result.effects),
        "seed": result.seed,
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "stable": result.stable,
        "state_source": result.state_source,
        "loops": {LOOP_NAMES[r.loop]: _loop_json(result, r) for r in result.reports},
        "tracking": result.tracking(),
        "estimation": result.estimation_errors(),
    }


def write_json(result: VerificationResult, path: Path) -> None:
    Path(path).write_text(json.dumps(to_json(result), indent=2) + "\n", encoding="utf-8")
