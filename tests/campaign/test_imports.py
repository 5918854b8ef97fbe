"""Dask and pyarrow are the campaign's: the vehicle's processes never import them."""

import subprocess
import sys

HEAVY = ("dask", "distributed", "pyarrow")


def imported_by(code: str) -> list[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()


def test_the_autopilot_and_the_simulator_do_not_import_dask_or_pyarrow():
    assert imported_by("import autopilot, autopilot.vehicle, autopilot.mavlink, autopilot.__main__, "
                       "sim, sim.simulator, sim.hil_link, sim.__main__") == []


def test_the_verification_flight_and_the_batch_kernel_do_not_either():
    assert imported_by("import verification.run, verification.batch.fly, gcs_tools.cli") == []


def test_the_campaign_does():
    assert imported_by("import verification.campaign.run, verification.campaign.table as t\n"
                       "t.schema({})\nimport distributed") == ["dask", "distributed", "pyarrow"]
