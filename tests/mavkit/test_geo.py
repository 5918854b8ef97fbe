"""mavkit.geo: the flat-earth conversion and the one default home."""

from __future__ import annotations

import math

import pytest

from mavkit.geo import EARTH_RADIUS_M, PX4_SITL_HOME, geodetic_to_ned, ned_to_geodetic

HOMES = [PX4_SITL_HOME, (47.0, 8.0, 400.0), (-33.9, 151.2, 5.0), (0.0, -179.9, -20.0)]


@pytest.mark.parametrize("home", HOMES)
@pytest.mark.parametrize("ned", [(0.0, 0.0, 0.0), (1000.0, -500.0, -20.0), (-3.0, 4.0, 2.5),
                                 (2500.0, 2500.0, -120.0)])
def test_round_trip(home, ned):
    lat, lon, alt = ned_to_geodetic(*ned, home)
    assert geodetic_to_ned(lat, lon, alt, home) == pytest.approx(ned, abs=1e-6)
    assert alt == home[2] - ned[2]


@pytest.mark.parametrize("home", HOMES)
def test_north_and_east_are_arcs_on_the_wgs84_equatorial_sphere(home):
    lat, lon, _ = ned_to_geodetic(1000.0, -500.0, 0.0, home)
    assert math.radians(lat - home[0]) * EARTH_RADIUS_M == pytest.approx(1000.0)
    assert math.radians(lon - home[1]) * EARTH_RADIUS_M * math.cos(math.radians(home[0])) == \
        pytest.approx(-500.0)
    assert EARTH_RADIUS_M == 6_378_137.0                      # WGS-84 semi-major axis


def test_distances_agree_with_the_great_circle_to_centimetres_over_a_kilometre():
    lat0, lon0, _ = PX4_SITL_HOME
    for north, east in [(700.0, 700.0), (-1000.0, 0.0), (0.0, 1000.0)]:
        lat, lon, _ = ned_to_geodetic(north, east, 0.0, PX4_SITL_HOME)
        p0, p1, dlon = math.radians(lat0), math.radians(lat), math.radians(lon - lon0)
        h = math.sin((p1 - p0) / 2) ** 2 + math.cos(p0) * math.cos(p1) * math.sin(dlon / 2) ** 2
        great_circle_m = 2 * EARTH_RADIUS_M * math.asin(math.sqrt(h))
        assert great_circle_m == pytest.approx(math.hypot(north, east), abs=0.05)


def test_every_default_home_is_px4s():
    """The code defaults of both processes, the launcher and the command lines."""
    from autopilot.__main__ import build_parser as autopilot_parser
    from autopilot.__main__ import vehicle_home
    from autopilot.mavlink.node import NodeConfig
    from airframes import load_airframe
    from autopilot.navigator import Navigator
    from autopilot.params import ParamStore
    from autopilot.vehicle import Vehicle
    from gcs_tools.cli import build_parser as sectorpilot_parser
    from gcs_tools.launcher import SitlOptions
    from sim.__main__ import _parser as sim_parser
    from sim.__main__ import _per_vehicle
    from sim.hil_messages import Home, HilEncoder

    assert PX4_SITL_HOME == (47.397742, 8.545594, 488.0)       # PX4's PX4_HOME_LAT/LON/ALT
    assert NodeConfig(("127.0.0.1", 0), []).home == PX4_SITL_HOME
    assert Navigator().home.origin == PX4_SITL_HOME
    assert Vehicle(ParamStore(load_airframe("starmac"))).navigator.home.origin == PX4_SITL_HOME
    assert Home() == HilEncoder().home == PX4_SITL_HOME
    assert vehicle_home(autopilot_parser().parse_args([])) == PX4_SITL_HOME
    assert _per_vehicle(sim_parser().parse_args(["--airframe", "starmac"]).home, 1, "--home", Home()) == [
        PX4_SITL_HOME]
    sitl = sectorpilot_parser().parse_args(["sitl"])
    assert tuple(map(float, sitl.home.split(","))) == PX4_SITL_HOME
    assert tuple(map(float, SitlOptions().home.split(","))) == PX4_SITL_HOME
