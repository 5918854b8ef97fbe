"""Shared fixtures for the simulator's physics tests."""

from __future__ import annotations

import pytest

from airframes import load_airframe


@pytest.fixture(scope="session")
def starmac():
    return load_airframe("starmac")


@pytest.fixture(scope="session")
def hummingbird():
    return load_airframe("hummingbird")


@pytest.fixture(scope="session", params=["starmac", "hummingbird"])
def airframe(request):
    """Each built-in airframe in turn."""
    return load_airframe(request.param)

