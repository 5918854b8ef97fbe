"""`sectorpilot status --all`: every vehicle of a fleet heard on the one ground-station port."""

from __future__ import annotations

import json
import math

import pytest

from gcs_tools.launcher import free_udp_port
from tests.estimate_bounds import estimate_bound
from tests.clients.fleet_support import start_fleet  # noqa: F401 (the fixture)

from .ground import assert_one_line_error, sectorpilot


def test_status_all_lists_every_vehicle_of_the_fleet_on_the_gcs_port(start_fleet):  # noqa: F811
    sitl = start_fleet(3, speed="2")
    url = f"udpin://0.0.0.0:{sitl.fleet[0].gcs_remote[1]}"
    p = sectorpilot("status", "--all", "--connect", url, "--json")
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["connect"] == url
    vehicles = s["vehicles"]
    assert [v["system_id"] for v in vehicles] == [1, 2, 3]
    for k, (v, home) in enumerate(zip(vehicles, sitl.options.vehicle_homes())):
        bound_h, bound_v = estimate_bound(k)      # vehicle k's sensors have seed k
        lat, lon, alt = (float(x) for x in home.split(","))
        assert v["autopilot"] == "PX4" and v["connected"] is True
        assert v["armed"] is False and v["flight_mode"] == "Hold" and v["landed_state"] == "ON_GROUND"
        tol_deg = bound_h / 111_000.0             # the estimate: home within the receiver's error
        assert v["global"]["lat_deg"] == pytest.approx(lat, abs=tol_deg)
        assert v["global"]["lon_deg"] == pytest.approx(lon, abs=tol_deg / math.cos(math.radians(lat)))
        assert v["global"]["alt_amsl_m"] == pytest.approx(alt, abs=0.5 + bound_v)
    human = sectorpilot("status", "--all", "--connect", url, "--listen", "2")
    assert human.returncode == 0 and human.stdout.startswith(f"3 vehicles on {url}")
    rows = [line.split() for line in human.stdout.splitlines()[2:]]
    assert [r[0] for r in rows] == ["1", "2", "3"] and all(r[2] == "Hold" and r[3] == "disarmed" for r in rows)


def test_status_all_with_nobody_there_says_so_and_bad_listen_is_refused():
    url = f"udpin://0.0.0.0:{free_udp_port()}"
    p = sectorpilot("status", "--all", "--connect", url, "--listen", "1.5")
    assert p.returncode == 1 and p.stdout.strip() == f"0 vehicles on {url}"
    assert_one_line_error(sectorpilot("status", "--all", "--listen", "0"), 2, "--listen")
