"""Run a campaign on Dask: batches of flights as tasks, one Parquet part per batch, resumable.

The plan (:meth:`CampaignSpec.plan`) is split into batches of ``spec.batch`` consecutive
flights of one flight program; each batch is one Dask task (:func:`fly_task`), flown by the
batch kernel (:func:`verification.batch.fly.fly_batch`; without numba, one flight at a time by
run_verification). The driver writes each finished batch as ``flights/part-NNNNN.parquet``
(written to a temporary name, synced, then renamed: a part is there whole or not at all)
and, when every part is there, ``summary.json``. Started again on the same directory, it
flies only the batches whose part is missing. What a batch holds depends on the spec alone,
and each flight on its own parameters and seed, so the table is the same whatever the
number of workers, the scheduler or the interruptions.

``OUT/campaign.json`` records the spec (and a fingerprint of it, of its airframe file and of
its flight files) and the wall time of each run; a directory holding another campaign is
refused.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from airframes import Airframe

from .spec import PERTURBABLE, CampaignSpec, FlightJob, vehicle_inputs
from .table import row, schema

FORMAT = "sectorpilot-campaign/1"
PARTS = "flights"


class CampaignError(Exception):
    """A campaign that cannot run (output directory, scheduler), in one line."""


@dataclass(frozen=True)
class BatchTask:
    """One Dask task: a batch of flights of one flight program."""

    number: int
    airframe: Airframe
    flight: object              # autopilot.flights.Flight (its setpoint is a closure: cloudpickled)
    effects: frozenset
    physics_rate_hz: float
    jobs: tuple[FlightJob, ...]


def fly_task(task: BatchTask) -> list[dict]:
    """Fly a batch (on a worker); its rows, in index order."""
    from verification.batch._jit import AVAILABLE
    from verification.batch.fly import BatchVehicle, fly_alone, fly_batch

    vehicles = []
    for job in task.jobs:
        params, plant, wind, digital = vehicle_inputs(task.airframe, job.values)
        vehicles.append(BatchVehicle(params, plant, job.seed, wind, digital))
    if AVAILABLE:
        results = fly_batch(task.airframe, task.flight, vehicles, task.effects, task.physics_rate_hz)
    else:
        results = [fly_alone(task.airframe, task.flight, v, task.effects, task.physics_rate_hz)
                   for v in vehicles]
    return [row(job, r) for job, r in zip(task.jobs, results)]


def batches(spec: CampaignSpec) -> list[BatchTask]:
    flights = dict(zip(spec.flight_names(), spec.flights()))
    tasks, jobs = [], spec.plan()
    for name in spec.flight_names():
        mine = [j for j in jobs if j.flight == name]
        for start in range(0, len(mine), spec.batch):
            tasks.append(BatchTask(len(tasks), spec.airframe, flights[name], spec.effects,
                                   spec.physics_rate_hz, tuple(mine[start:start + spec.batch])))
    return tasks


def part_path(out: Path, number: int) -> Path:
    return out / PARTS / f"part-{number:05d}.parquet"


def parameter_types(spec: CampaignSpec) -> dict[str, bool]:
    return {p.name: PERTURBABLE[p.name].integer for p in spec.parameters}


def write_part(out: Path, number: int, rows: list[dict], spec: CampaignSpec) -> Path:
    """The batch's rows as one Parquet file, committed atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = part_path(out, number)
    tmp = path.with_name(path.name + ".tmp")
    table = pa.Table.from_pylist(rows, schema=schema(parameter_types(spec)))
    with open(tmp, "wb") as f:
        pq.write_table(table, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def read_table(out: Path):
    """Every part, in batch order, as one pyarrow Table."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = sorted((Path(out) / PARTS).glob("part-*.parquet"))
    return pa.concat_tables([pq.read_table(p) for p in parts])


def load_manifest(out: Path) -> dict:
    path = Path(out) / "campaign.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CampaignError(f"{out}: not a campaign directory (no campaign.json)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CampaignError(f"{path}: cannot read: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CampaignError(f"{path}: not a sectorpilot campaign ({FORMAT})")
    return doc


def prepare(spec: CampaignSpec, out: Path, spec_path: Path | None, n_batches: int) -> dict:
    """Create the output directory, or check that it holds this campaign; the manifest."""
    manifest = {"format": FORMAT, "fingerprint": spec.fingerprint, "spec": spec.to_json(),
                "batches": n_batches, "runs": []}
    if (out / "campaign.json").exists():
        old = load_manifest(out)
        if old.get("fingerprint") != spec.fingerprint:
            raise CampaignError(f"{out} holds another campaign ({old.get('spec', {}).get('name', '?')}, "
                                "or a different spec): choose another --out")
        if old.get("spec", {}).get("batch") != spec.batch:
            raise CampaignError(f"{out} was started with batch = {old['spec'].get('batch')}: resume "
                                "it with the same batch size")
        manifest["runs"] = old.get("runs", [])
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise CampaignError(f"{out}: exists and is not an empty directory or a campaign")
    (out / PARTS).mkdir(parents=True, exist_ok=True)
    for stale in (out / PARTS).glob("*.tmp"):
        stale.unlink()
    if spec_path is not None and not (out / "spec.toml").exists():
        shutil.copyfile(spec_path, out / "spec.toml")
    _write_json(out / "campaign.json", manifest)
    return manifest


def _write_json(path: Path, doc: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(tmp, path)


class Progress:
    """A line on stderr per finished batch: flights done, elapsed, remaining, speed."""

    def __init__(self, total: int, done: int, enabled: bool = True, stream=None):
        self.total, self.done, self.enabled = total, done, enabled
        self.stream = stream or sys.stderr
        self.t0 = time.monotonic()
        self.flown = 0
        self.sim_s = 0.0

    def batch(self, flights: int, sim_s: float) -> None:
        self.done += flights
        self.flown += flights
        self.sim_s += sim_s
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.t0
        left = elapsed / self.flown * (self.total - self.done) if self.flown else 0.0
        self.stream.write(f"campaign: {self.done}/{self.total} flights ({100 * self.done / self.total:.1f} %), "
                          f"{elapsed:.1f} s, about {_duration(left)} left, "
                          f"{self.sim_s / max(elapsed, 1e-9):.0f} vehicle-s/s\n")
        self.stream.flush()


def _duration(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min"


def _client(scheduler: str | None, workers: int | None):
    """(client, cluster or None): an existing scheduler, or a local cluster of processes."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise CampaignError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from None
    n = workers or len(os.sched_getaffinity(0))
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_campaign(spec: CampaignSpec, out: Path, scheduler: str | None = None,
                 workers: int | None = None, spec_path: Path | None = None,
                 progress: bool = True, on_part: Callable[[int], None] | None = None) -> dict:
    """Fly every batch not yet written; write the summary; return it."""
    from .summary import summarise

    out = Path(out)
    tasks = batches(spec)
    manifest = prepare(spec, out, spec_path, len(tasks))
    todo = [t for t in tasks if not part_path(out, t.number).exists()]
    done = spec.n_flights - sum(len(t.jobs) for t in todo)
    if done and progress:
        print(f"campaign: resuming: {len(tasks) - len(todo)} of {len(tasks)} batches "
              f"({done} flights) already written", file=sys.stderr)
    started, wall0 = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), time.monotonic()
    meter = Progress(spec.n_flights, done, progress)
    run = {"started_utc": started, "flights": 0, "wall_s": 0.0,
           "scheduler": scheduler or f"local ({workers or len(os.sched_getaffinity(0))} workers)"}
    if todo:
        from distributed import as_completed

        client, cluster = _client(scheduler, workers)
        try:
            futures = {client.submit(fly_task, t, key=f"sectorpilot-{spec.fingerprint[:12]}-{t.number:05d}",
                                     pure=False): t for t in todo}
            for future in as_completed(futures):
                task = futures[future]
                rows = future.result()
                write_part(out, task.number, rows, spec)
                meter.batch(len(rows), sum(r["sim_time_s"] for r in rows))
                run["flights"] += len(rows)
                if on_part is not None:
                    on_part(task.number)
        finally:
            run["wall_s"] = round(time.monotonic() - wall0, 3)
            manifest["runs"].append(run)
            _write_json(out / "campaign.json", manifest)
            client.close()
            if cluster is not None:
                cluster.close()
    summary = summarise(spec.to_json(), read_table(out), manifest["runs"])
    _write_json(out / "summary.json", summary)
    return summary
