"""Table II side by side, the tracking summary, and the JSON document."""

from __future__ import annotations

import json
from pathlib import Path

from autopilot.core import Loop, SectorReport, Status

from .run import VerificationResult, paper_a

LOOP_KEYS = {Loop.ANGULAR_MOMENTUM: "angular_momentum", Loop.ATTITUDE: "attitude",
             Loop.VELOCITY: "velocity", Loop.POSITION: "position"}
LOOP_LABELS = {Loop.ANGULAR_MOMENTUM: "angular momentum (k_yw)", Loop.ATTITUDE: "attitude (k_eta)",
               Loop.VELOCITY: "inertial velocity (k_vI)", Loop.POSITION: "position (k_zeta)"}
STATUS_KEYS = {Status.SATISFIED: "satisfied", Status.VIOLATED: "violated",
               Status.INSUFFICIENT_EXCITATION: "insufficient_excitation"}


def _num(value: float | None, width: int = 10, fmt: str = ".4g") -> str:
    """Right-aligned in ``width`` with at least one space before it."""
    return " " + f"{'-' if value is None else format(value, fmt):>{width - 1}}"


def table_ii(result: VerificationResult) -> str:
    """The reproduced Table II next to the paper's, one loop a row."""
    head = (f"{'loop':<26}{'k':>10}{'a paper':>10}{'a':>10}{'-1/a':>10}{'margin':>10}"
            f"{'a window':>10}  verdict")
    rows = [head, "-" * len(head)]
    for r in result.reports:
        rows.append(f"{LOOP_LABELS[r.loop]:<26}{_num(r.k)}{_num(paper_a(result.airframe, r.loop))}"
                    f"{_num(r.a)}{_num(r.bound)}{_num(r.margin)}{_num(r.a_windowed)}  "
                    f"{STATUS_KEYS[r.status].replace('_', ' ')}")
    return "\n".join(rows)


def summary(result: VerificationResult) -> str:
    tr = result.tracking()
    effects = ", ".join(sorted(result.effects)) or "none"
    ratio = result.sim_time_s / result.wall_time_s if result.wall_time_s > 0 else float("inf")
    lines = [
        f"{result.airframe.name}, flight '{result.flight.name}' ({result.flight.description}), "
        f"effects: {effects}, seed {result.seed}",
        "",
        table_ii(result),
        "",
        f"tracking error |zeta_d - zeta|: rms {tr['rms_m']:.4f} m, max {tr['max_m']:.4f} m, "
        f"final {tr['final_m']:.4f} m",
        f"sim time {result.sim_time_s:.2f} s, wall time {result.wall_time_s:.2f} s, "
        f"{ratio:.1f}x real time",
    ]
    if not result.stable:
        lines.append(f"DIVERGED at t = {result.sim_time_s:.2f} s")
    return "\n".join(lines)


def _loop_json(result: VerificationResult, r: SectorReport) -> dict:
    return {"k": r.k, "a": r.a, "a_paper": paper_a(result.airframe, r.loop), "bound": r.bound,
            "margin": r.margin, "a_windowed": r.a_windowed, "input_energy": r.input_energy,
            "status": STATUS_KEYS[r.status]}


def to_json(result: VerificationResult) -> dict:
    return {
        "airframe": result.airframe.name,
        "flight": result.flight.name,
        "effects": sorted(result.effects),
        "seed": result.seed,
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "stable": result.stable,
        "loops": {LOOP_KEYS[r.loop]: _loop_json(result, r) for r in result.reports},
        "tracking": result.tracking(),
    }


def write_json(result: VerificationResult, path: Path) -> None:
    Path(path).write_text(json.dumps(to_json(result), indent=2) + "\n", encoding="utf-8")
