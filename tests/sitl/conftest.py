"""Fixtures for tests that run the two SITL processes on free ports."""

from __future__ import annotations

import time

import pytest

from gcs_tools.launcher import Sitl, SitlOptions, free_udp_port  # noqa: F401 (used by the tests)


def sitl_options(**overrides) -> SitlOptions:
    """Options with every port free and chosen by the test; the processes block rather than
    poll for each other (``pin_cpu="none"``: the suite runs other tests on the same cores,
    docs/testing.md) unless the test asks for a placement."""
    base = dict(speed="max", log_dir=None, hil_port=0, gcs_port=free_udp_port(),
                api_port=free_udp_port(), gcs_local_port=0, api_local_port=0, pin_cpu="none")
    base.update(overrides)
    return SitlOptions(**base)


@pytest.fixture
def start_sitl():
    """Start a SITL with the given options; every one started is stopped at teardown."""
    started: list[Sitl] = []

    def start(**overrides):
        sitl = Sitl(sitl_options(**overrides))
        started.append(sitl)
        return sitl, sitl.start()
    yield start
    for sitl in started:
        sitl.stop()


def recv(conn, kind: str, timeout_s: float = 20.0, condition=lambda m: True):
    """The next message of this type satisfying ``condition`` (pymavlink mavutil connection)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=kind, blocking=True, timeout=0.5)
        if msg is not None and condition(msg):
            return msg
    raise AssertionError(f"no {kind} within {timeout_s} s")
