"""The campaign table: one row per flight, its columns and their types (Parquet via pyarrow).

Columns: ``index``, ``flight``, ``grid_point``, ``sample``, ``seed``; one column per perturbed
parameter (the value flown, in the parameter's unit); ``stable``, ``diverged``,
``sim_time_s`` (flown until, the divergence time if it diverged); ``tracking_rms_m``,
``tracking_max_m``, ``tracking_final_m`` (|zeta_d - zeta|); and for each loop
(``angular_momentum``, ``attitude``, ``velocity``, ``position``): ``{loop}_k``, ``{loop}_a``,
``{loop}_margin``, ``{loop}_status`` (the cumulative verdict of Corollary 1),
``{loop}_a_windowed``, ``{loop}_margin_windowed``, ``{loop}_status_windowed`` (Corollary 1
applied to the windowed estimate at the end), ``{loop}_input_energy``,
``{loop}_t_first_violation_s`` and ``{loop}_t_first_violation_windowed_s`` (simulation time at
the end of the control period whose sample first made the verdict VIOLATED; null: never).
a and margin are null while a loop's input energy stays below eps_min.
"""

from __future__ import annotations

from verification.schema import LOOP_NAMES

LOOP_COLUMNS = (("k", "float64"), ("a", "float64"), ("margin", "float64"), ("status", "string"),
                ("a_windowed", "float64"), ("margin_windowed", "float64"),
                ("status_windowed", "string"), ("input_energy", "float64"),
                ("t_first_violation_s", "float64"), ("t_first_violation_windowed_s", "float64"))
HEAD_COLUMNS = (("index", "int64"), ("flight", "string"), ("grid_point", "int64"),
                ("sample", "int64"), ("seed", "int64"))
RESULT_COLUMNS = (("stable", "bool_"), ("diverged", "bool_"), ("sim_time_s", "float64"),
                  ("tracking_rms_m", "float64"), ("tracking_max_m", "float64"),
                  ("tracking_final_m", "float64"))


def column_types(parameters: dict[str, bool]) -> list[tuple[str, str]]:
    """(name, type) of every column; ``parameters``: name -> integer-valued."""
    loops = [(f"{loop}_{name}", kind) for loop in LOOP_NAMES for name, kind in LOOP_COLUMNS]
    params = [(name, "int64" if integer else "float64") for name, integer in parameters.items()]
    return [*HEAD_COLUMNS, *params, *RESULT_COLUMNS, *loops]


def schema(parameters: dict[str, bool]):
    import pyarrow as pa
    return pa.schema([(name, getattr(pa, kind)()) for name, kind in column_types(parameters)])


def row(job, result) -> dict:
    """One flight's row: a :class:`~verification.campaign.spec.FlightJob` and its
    :class:`~verification.batch.fly.BatchFlight`."""
    out = {"index": job.index, "flight": job.flight, "grid_point": job.grid_point,
           "sample": job.sample, "seed": job.seed, **job.values,
           "stable": result.stable, "diverged": not result.stable, "sim_time_s": result.sim_time_s,
           **{f"tracking_{k}": v for k, v in result.tracking.items()}}
    for r, windowed, t, tw in zip(result.reports, result.windowed_status, result.first_violation_s,
                                  result.first_windowed_violation_s):
        loop = LOOP_NAMES[r.loop]
        margin_w = -r.k * r.a_windowed if r.a_windowed is not None else None
        out.update({f"{loop}_k": r.k, f"{loop}_a": r.a, f"{loop}_margin": r.margin,
                    f"{loop}_status": r.status.key, f"{loop}_a_windowed": r.a_windowed,
                    f"{loop}_margin_windowed": margin_w, f"{loop}_status_windowed": windowed.key,
                    f"{loop}_input_energy": r.input_energy, f"{loop}_t_first_violation_s": t,
                    f"{loop}_t_first_violation_windowed_s": tw})
    return out
