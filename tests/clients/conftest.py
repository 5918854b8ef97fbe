"""Ground-station client tests: the SITL fixtures of tests/sitl, and the session's shared
vehicles (``shared_sitl``: reset between tests instead of started for each)."""

import os

import pytest
from pymavlink import mavutil

from tests.sitl.conftest import free_udp_port, recv, sitl_options, start_sitl  # noqa: F401


@pytest.fixture
def shared_sitl(sitl_pool):
    """``shared_sitl(speed=..., airframe=..., **options)``: the session's vehicle with these
    options (as ``start_sitl``'s, free ports, no .tlog, the true trajectory recorded), reset
    at rest at the origin, disarmed and ready to arm, with its parameters as at start
    (gcs_tools.pytest_plugin.SitlHandle: ``endpoints``, ``truth()``, ``reset()``). For tests
    that need no fresh process: no kill or restart, no signing key, no ``--fail``."""
    def get(speed: str = "max", **options):
        return sitl_pool(speed=speed, log_dir=None, record=True, **options)
    return get


@pytest.fixture(autouse=True)
def mavlink2_all_dialect():
    """pymavlink clients as the tools run them: MAVLink 2, dialect ``all`` (which has the
    standard-modes messages only in its v2 build); the global dialect is restored after."""
    saved = os.environ.get("MAVLINK20")
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect("all")
    yield
    if saved is None:
        os.environ.pop("MAVLINK20", None)
    else:
        os.environ["MAVLINK20"] = saved
    mavutil.set_dialect("all")
