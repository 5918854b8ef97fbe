"""Ground-station client tests: the SITL fixtures of tests/sitl, shared."""

import os

import pytest
from pymavlink import mavutil

from tests.sitl.conftest import free_udp_port, recv, sitl_options, start_sitl  # noqa: F401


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
