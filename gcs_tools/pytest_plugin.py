"""The ``sitl`` pytest fixture, for users' own SITL integration tests.

Installed with sectorpilot and registered through the ``pytest11`` entry point,
so any project that depends on sectorpilot can write::

    import pytest
    from mavsdk.asyncio import Mavsdk, Configuration, ComponentType

    @pytest.mark.sitl(airframe="hummingbird", speed="10")
    def test_it_flies(sitl):
        ...  # connect to sitl.api_url (MAVSDK) or sitl.gcs_url (pymavlink, MAVProxy)

The fixture starts ``python -m sim`` and ``python -m autopilot`` on free ports
(never the well-known 14540/14550/4560), yields a :class:`SitlHandle`, and
always stops both processes, whatever the test does. Options, in order of
precedence: the ``sitl`` marker's keywords, then ``--sitl-airframe``,
``--sitl-speed``, ``--sitl-instance`` and ``--sitl-state-source`` on the pytest command
line. The state source is the estimator by default (``state_source="ground-truth"`` flies
the simulator's truth); the fixture returns once the estimate allows arming.

With ``@pytest.mark.sitl(signing_key=True)`` the vehicle gets a fresh MAVLink 2
signing key (the GCS link then requires signing, the API link accepts MAVSDK
unsigned; ``gcs_signing=``/``api_signing=`` change that), and the handle's
``signing_key`` holds it for the test's own client::

    conn = mavutil.mavlink_connection(sitl.gcs_url, source_system=255)
    conn.setup_signing(sitl.signing_key)
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from .launcher import Endpoints, Sitl, SitlOptions, free_udp_port


@dataclass(frozen=True)
class SitlHandle:
    api_url: str            # MAVSDK: udpin://0.0.0.0:PORT
    gcs_url: str            # pymavlink / MAVProxy: udpin:127.0.0.1:PORT
    log_dir: Path           # where the autopilot writes its .tlog
    endpoints: Endpoints
    sitl: Sitl
    signing_key: bytes | None = None    # the vehicle's key (marker signing_key=True or a file)

    @property
    def tlog(self) -> Path | None:
        return self.endpoints.tlog

    @property
    def sysid(self) -> int:
        return self.endpoints.sysid


def pytest_addoption(parser) -> None:
    group = parser.getgroup("sectorpilot", "sectorpilot SITL fixture")
    group.addoption("--sitl-airframe", default="starmac", help="airframe of the sitl fixture")
    group.addoption("--sitl-speed", default="10", help="simulation speed of the sitl fixture (N or max)")
    group.addoption("--sitl-instance", type=int, default=0, help="instance (system id 1 + I)")
    group.addoption("--sitl-state-source", default="estimator", choices=("estimator", "ground-truth"),
                    help="state source of the sitl fixture (default estimator, as PX4 SITL)")


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "sitl(airframe=..., speed=..., instance=..., **options): "
                                       "options of the sitl fixture (any SitlOptions field)")


@pytest.fixture
def sitl(request, tmp_path_factory):
    marker = request.node.get_closest_marker("sitl")
    chosen = dict(marker.kwargs) if marker else {}
    opt = request.config.getoption
    log_dir = Path(chosen.pop("log_dir", tmp_path_factory.mktemp("sitl-logs")))
    key_file = chosen.pop("signing_key", None)
    if key_file is True:
        from autopilot.mavlink.signing import KEY_BYTES, write_key
        key_file = tmp_path_factory.mktemp("sitl-key") / "vehicle.key"
        write_key(key_file, os.urandom(KEY_BYTES))
    options = SitlOptions(
        airframe=chosen.pop("airframe", opt("--sitl-airframe")),
        speed=str(chosen.pop("speed", opt("--sitl-speed"))),
        instance=chosen.pop("instance", opt("--sitl-instance")),
        state_source=chosen.pop("state_source", opt("--sitl-state-source")),
        log_dir=log_dir, hil_port=0, gcs_port=free_udp_port(), api_port=free_udp_port(),
        gcs_local_port=0, api_local_port=0, signing_key=key_file, **chosen)
    runner = Sitl(options)
    try:
        endpoints = runner.start()
        key = None
        if key_file:
            from autopilot.mavlink.signing import load_key
            key = load_key(key_file)
        yield SitlHandle(endpoints.api_url, endpoints.gcs_url, log_dir, endpoints, runner, key)
    finally:
        runner.stop()
