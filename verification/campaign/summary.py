"""A campaign's summary (``summary.json``) from its table: verdict counts, margins, tracking.

Per loop: how many flights satisfy Corollary 1 (the cumulative verdict at the end), violate
it, or never had enough excitation; how many violate it *and* flew on without diverging
("violated yet stable": the corollary is sufficient, not necessary); how many ever had the
windowed estimate violate it; quantiles of the margin -k a and of the time of the first
violation. Also the tracking error's quantiles, and the speed of the runs.
"""

from __future__ import annotations

import math

import numpy as np

from verification.schema import LOOP_NAMES

QUANTILES = {"min": 0.0, "p05": 0.05, "median": 0.5, "p95": 0.95, "max": 1.0}


def column(table, name: str) -> np.ndarray:
    """A column as a numpy array; a null float is NaN."""
    values = table.column(name).to_pylist()
    if values and isinstance(next((v for v in values if v is not None), 0.0), str):
        return np.array(values, dtype=object)
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def quantiles(values: np.ndarray) -> dict[str, float] | None:
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return None
    return {k: float(np.quantile(finite, q)) for k, q in QUANTILES.items()}


def loop_summary(table, loop: str, stable: np.ndarray) -> dict:
    status = column(table, f"{loop}_status")
    n = len(status)
    violated = status == "violated"
    ever_windowed = np.isfinite(column(table, f"{loop}_t_first_violation_windowed_s"))
    return {
        "satisfied": int(np.sum(status == "satisfied")), "violated": int(np.sum(violated)),
        "insufficient_excitation": int(np.sum(status == "insufficient_excitation")),
        "satisfied_fraction": float(np.mean(status == "satisfied")) if n else math.nan,
        "violated_yet_stable": int(np.sum(violated & stable)),
        "windowed_ever_violated": int(np.sum(ever_windowed)),
        "margin": quantiles(column(table, f"{loop}_margin")),
        "first_violation_s": quantiles(column(table, f"{loop}_t_first_violation_s")),
    }


def summarise(spec: dict, table, runs: list[dict]) -> dict:
    stable = column(table, "stable").astype(bool)
    sim_s = float(np.sum(column(table, "sim_time_s")))
    wall = float(sum(r.get("wall_s", 0.0) for r in runs))
    flights = column(table, "flight")
    doc = {
        "campaign": spec["name"], "airframe": spec["airframe"], "flights": spec["flights"],
        "effects": spec["effects"], "seed": spec["seed"], "samples": spec["samples"],
        "grid_points": spec["grid_points"], "parameters": spec["parameters"],
        "n_flights": table.num_rows, "stable": int(np.sum(stable)), "diverged": int(np.sum(~stable)),
        "loops": {loop: loop_summary(table, loop, stable) for loop in LOOP_NAMES},
        "tracking": {k: quantiles(column(table, f"tracking_{k}")) for k in ("rms_m", "max_m", "final_m")},
        "vehicle_seconds": sim_s, "wall_s": wall,
        "vehicle_seconds_per_wall_s": sim_s / wall if wall > 0 else None,
        "runs": runs,
    }
    if len(spec["flights"]) > 1:
        doc["by_flight"] = {}
        for name in spec["flights"]:
            mine = table.filter(np.asarray(flights == name))
            s = column(mine, "stable").astype(bool)
            doc["by_flight"][name] = {"n_flights": mine.num_rows, "diverged": int(np.sum(~s)),
                                      "loops": {loop: loop_summary(mine, loop, s) for loop in LOOP_NAMES}}
    return _finite(doc)


def _finite(value):
    """NaN and infinities as null (JSON has neither)."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
