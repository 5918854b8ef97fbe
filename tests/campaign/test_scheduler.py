"""--scheduler: the campaign on an existing Dask cluster (a scheduler and a worker started here)."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pytest

from verification.campaign.run import batches, fly_task, parameter_types, read_table
from verification.campaign.spec import load_spec
from verification.campaign.table import schema

from .specs import SMALL, write

BIN = Path(sys.executable).parent


@pytest.fixture
def cluster(tmp_path):
    """A scheduler on a free port of 127.0.0.1 and one worker; both stopped afterwards."""
    info = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(info)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--nthreads", "1",
                                       "--nworkers", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_a_campaign_on_an_existing_cluster(tmp_path, cluster):
    spec = write(tmp_path, SMALL.replace("samples = 8", "samples = 2"))
    proc = subprocess.run([str(BIN / "sectorpilot"), "campaign", str(spec), "--scheduler", cluster,
                           "--out", "out"], cwd=tmp_path, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stderr
    loaded = load_spec(spec)
    expected = pa.Table.from_pylist([row for task in batches(loaded) for row in fly_task(task)],
                                    schema=schema(parameter_types(loaded)))
    assert read_table(tmp_path / "out").equals(expected)
    manifest = json.loads((tmp_path / "out" / "campaign.json").read_text())
    assert manifest["runs"][0]["scheduler"] == cluster
