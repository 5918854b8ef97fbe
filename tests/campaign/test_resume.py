"""A campaign killed mid-way resumes from the parts already written, losing nothing."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa

from verification.campaign.run import batches, fly_task, parameter_types, read_table
from verification.campaign.spec import load_spec
from verification.campaign.table import schema

from .specs import write

SECTORPILOT = str(Path(sys.executable).with_name("sectorpilot"))

SLOW = """
name = "slow"
airframe = "starmac"
flights = ["paper"]
effects = "flapping,drag"        # each period in the simulator's own kernel: about 0.2 s a flight
samples = 10
seed = 4
batch = 1

[parameters.m_kg]
uniform = [-0.1, 0.1]
relative = true
"""


def parts(out: Path) -> dict[str, tuple[int, int]]:
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "flights").glob("part-*.parquet")}


def test_a_killed_campaign_resumes_where_it_stopped(tmp_path):
    """A campaign process killed mid-way and started again (two Dask local clusters).
    Alone it takes about 16 s; in the parallel suite it runs in the niced CPU group (docs/testing.md), which takes what the SITL tests leave of the two cores, so its wall time there can pass 30 s."""
    spec = write(tmp_path, SLOW, "slow.toml")
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([SECTORPILOT, "campaign", str(spec), "--out", str(out), "--workers", "1"],
                            cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)        # its own process group: the driver and its workers
    try:
        deadline = time.monotonic() + 300
        while not parts(out) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        proc.stderr.close()
    written = parts(out)
    assert 1 <= len(written) < 10, written
    assert not (out / "summary.json").exists()
    (out / "flights" / "part-00009.parquet.tmp").write_bytes(b"half a file")   # as if killed mid-write

    resumed = subprocess.run([SECTORPILOT, "campaign", str(spec), "--out", str(out), "--workers", "1"],
                             cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    assert f"resuming: {len(written)} of 10 batches ({len(written)} flights) already written" in resumed.stderr
    after = parts(out)
    assert len(after) == 10 and not list((out / "flights").glob("*.tmp"))
    assert {name: after[name] for name in written} == written           # kept, not flown again
    assert (out / "summary.json").exists()

    # nothing lost: the table is the one an uninterrupted campaign gives
    loaded = load_spec(spec)
    rows = [row for task in batches(loaded) for row in fly_task(task)]
    expected = pa.Table.from_pylist(rows, schema=schema(parameter_types(loaded)))
    assert read_table(out).equals(expected)


def test_another_spec_in_the_same_directory_is_refused(tmp_path, capsys):
    """A campaign flown, then another spec refused in its directory. Alone it takes about 5 s; in the parallel suite it runs in the niced CPU group (docs/testing.md), which takes what the SITL tests leave of the two cores, so its wall time there can pass 30 s."""
    from gcs_tools.cli import main
    spec = write(tmp_path, SLOW.replace("samples = 10", "samples = 1"), "slow.toml")
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    capsys.readouterr()
    other = write(tmp_path, SLOW.replace("samples = 10", "samples = 1").replace("seed = 4", "seed = 5"), "other.toml")
    assert main(["campaign", str(other), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"sectorpilot campaign: error: {out} holds another campaign (slow, or a different spec): choose another --out"
    # the same spec again: everything is written, nothing to fly
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 0
