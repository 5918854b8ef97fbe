"""The JSON document of a verification flight (``sectorpilot verify --json``) and its names.

The names are shared with the figures (:mod:`verification.plotting`), the flight-log reader
and ``sectorpilot report``, which reads this document back. This module imports neither the
controller nor the simulator: the loops are indexed by their MAVLink enum value
(``SECTOR_LOOP``, which :class:`autopilot.core.Loop` carries); a status is written as its
:attr:`autopilot.core.Status.key`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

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


ESTIMATION_STATES = (("position_ned_m", "position N, E, D", "m"), ("velocity_ned_m_s", "velocity N, E, D", "m/s"),
                     ("euler_rad", "roll, pitch, yaw", "rad"))
"""The per-axis estimation error entries: key, title, unit."""


def wrap_rad(a):
    """Angles (or angle differences) wrapped into [-pi, pi)."""
    return (np.asarray(a, float) + math.pi) % (2.0 * math.pi) - math.pi


def estimation_errors(dp, dv, de) -> dict:
    """RMS and maximum absolute error per state and axis (``position_ned_m``,
    ``velocity_ned_m_s``, ``euler_rad``: ``rms`` and ``max``, 3 each) and the norms
    (``position_m``, ``velocity_m_s``: ``rms``, ``max``, ``horizontal_max``, ``vertical_max``)
    from per-sample errors, estimate minus truth, (n, 3) each; the angles wrapped here. Shared
    by ``sectorpilot verify`` (the run's trace) and ``sectorpilot report`` (a .tlog)."""
    dp, dv, de = np.asarray(dp, float), np.asarray(dv, float), wrap_rad(de)
    out = {}
    for (name, _, _), e in zip(ESTIMATION_STATES, (dp, dv, de)):
        out[name] = {"rms": np.sqrt(np.mean(e ** 2, axis=0)).tolist(), "max": np.abs(e).max(axis=0).tolist()}
    for name, e in (("position_m", dp), ("velocity_m_s", dv)):
        h, norm = np.hypot(e[:, 0], e[:, 1]), np.linalg.norm(e, axis=1)
        out[name] = {"rms": float(np.sqrt(np.mean(norm ** 2))), "max": float(norm.max()),
                     "horizontal_max": float(h.max()), "vertical_max": float(np.abs(e[:, 2]).max())}
    return out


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
