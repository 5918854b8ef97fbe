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
``--sitl-speed``, ``--sitl-instance``, ``--sitl-state-source`` and ``--sitl-telemetry-clock``
on the pytest command line. The two processes block while they wait for each other, also
at ``speed="max"`` (``pin_cpu="none"``: a machine running tests runs other work on the same
cores, where a busy-polling pair would take them; the marker's ``pin_cpu=`` changes it). The
state source is the estimator by default
(``state_source="ground-truth"`` flies the simulator's truth); the fixture returns once the
estimate allows arming.

With ``@pytest.mark.sitl(signing_key=True)`` the vehicle gets a fresh MAVLink 2
signing key (the GCS link then requires signing, the API link accepts MAVSDK
unsigned; ``gcs_signing=``/``api_signing=`` change that), and the handle's
``signing_key`` holds it for the test's own client::

    conn = mavutil.mavlink_connection(sitl.gcs_url, source_system=255)
    conn.setup_signing(sitl.signing_key)

Reset without restart: ``sitl.reset(north=, east=, yaw_deg=)`` puts the vehicle back at
rest on the ground (docs/sitl.md, *Reset without restart*) and returns when it is disarmed
and ready to arm. With ``@pytest.mark.sitl(shared=True, ...)`` the test gets a vehicle
shared by every test of the session with the same options, reset before each test (forced
disarm first, parameters back to their start values): the start-up cost is paid once.
``sitl.truth()`` (with ``record=True``) is the simulator's true trajectory since that reset.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from .launcher import Endpoints, Sitl, SitlOptions, free_udp_port

POOL_SIZE = 4
"""Shared vehicles kept at once (the least recently used one stops beyond this). Between its
tests a shared vehicle is paused (``Sitl.pause``: both processes stopped, lockstep time
standing still), so an idle one costs memory (about 0.5 GB), not CPU."""

RESET_TIMEOUT_S = 60.0
"""Wall time a reset may take (a loaded machine; the vehicle answers within a few steps)."""


@dataclass
class SitlHandle:
    api_url: str            # MAVSDK: udpin://0.0.0.0:PORT
    gcs_url: str            # pymavlink / MAVProxy: udpin:127.0.0.1:PORT
    log_dir: Path | None    # where the autopilot writes its .tlog (marker log_dir=None: no log)
    endpoints: Endpoints
    sitl: Sitl
    signing_key: bytes | None = None    # the vehicle's key (marker signing_key=True or a file)
    control_port: int | None = None     # the fixture's own link (an extra --link): reset, time_s
    record: Path | None = None          # the simulator's --record CSV (marker record=True or a path)
    reset_time_s: float | None = None   # simulation time of the last reset (None: none yet)
    _record_offset: int = 0

    @property
    def tlog(self) -> Path | None:
        return self.endpoints.tlog

    @property
    def sysid(self) -> int:
        return self.endpoints.sysid

    def _control(self):
        from pymavlink import mavutil

        from .reset_cmd import wait_heartbeat
        if self.control_port is None:
            raise RuntimeError("this SITL has no control link")
        conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{self.control_port}", source_system=254,
                                          source_component=190)
        if wait_heartbeat(conn, RESET_TIMEOUT_S) is None:
            conn.close()
            raise RuntimeError(f"no heartbeat from the vehicle on its control link ({self.sitl.poll()})")
        return conn

    def reset(self, north: float = 0.0, east: float = 0.0, yaw_deg: float = 0.0, *, force: bool = False,
              restore_params: bool = False, timeout_s: float = RESET_TIMEOUT_S) -> float:
        """MAV_CMD_SECTORPILOT_RESET: back at rest on the ground at the pose; returns, once the
        vehicle is disarmed, on the ground and ready to arm, its simulation time (s).
        ``force`` disarms first (even in the air); ``restore_params`` puts the parameters back
        to their start values. Raises :class:`gcs_tools.reset_cmd.ResetError` if refused."""
        from .reset_cmd import reset_vehicle
        conn = self._control()
        try:
            offset = self.record.stat().st_size if self.record and self.record.exists() else 0
            t = reset_vehicle(conn, self.sysid, north, east, yaw_deg, timeout_s, force=force,
                              restore_params=restore_params)
        finally:
            conn.close()
        self.reset_time_s, self._record_offset = t, offset
        return t

    def time_s(self) -> float:
        """The vehicle's simulation time now (s, from its ATTITUDE)."""
        conn = self._control()
        try:
            msg = conn.recv_match(type="ATTITUDE", blocking=True, timeout=RESET_TIMEOUT_S)
        finally:
            conn.close()
        if msg is None:
            raise RuntimeError("no ATTITUDE from the vehicle")
        return msg.time_boot_ms * 1e-3

    def truth(self, timeout_s: float = RESET_TIMEOUT_S) -> list[dict[str, float]]:
        """The simulator's true trajectory (rows of ``--record``: t, north, ...) from the last
        reset (or the start) to now, once the simulator has written it (it flushes every
        second of wall time)."""
        if self.record is None:
            raise RuntimeError("no record: mark the test sitl(record=True)")
        until = self.time_s()
        since = -math.inf if self.reset_time_s is None else self.reset_time_s
        deadline = time.monotonic() + timeout_s
        while True:
            rows = _read_rows(self.record, self._record_offset)
            if rows and rows[-1]["t"] >= until:
                return [r for r in rows if r["t"] >= since]
            if time.monotonic() > deadline:
                raise RuntimeError(f"the record does not reach t = {until:g} s")
            time.sleep(0.1)


def _read_rows(path: Path, offset: int) -> list[dict[str, float]]:
    """The complete CSV rows of ``path`` after byte ``offset`` (a partial line there and at
    the end skipped)."""
    with open(path, "rb") as f:
        header = f.readline().decode().strip().split(",")
        if offset > f.tell():
            f.seek(offset - 1)
            f.readline()                    # the rest of the line the offset falls in
        data = f.read().decode()
    lines = data.split("\n")[:-1]          # the last piece is not a whole line yet
    return [dict(zip(header, map(float, line.split(",")))) for line in lines if line.count(",") == len(header) - 1]


def pytest_addoption(parser) -> None:
    group = parser.getgroup("sectorpilot", "sectorpilot SITL fixture")
    group.addoption("--sitl-airframe", default="starmac", help="airframe of the sitl fixture")
    group.addoption("--sitl-speed", default="10", help="simulation speed of the sitl fixture (N or max)")
    group.addoption("--sitl-instance", type=int, default=0, help="instance (system id 1 + I)")
    group.addoption("--sitl-state-source", default="estimator", choices=("estimator", "ground-truth"),
                    help="state source of the sitl fixture (default estimator, as PX4 SITL)")
    group.addoption("--sitl-telemetry-clock", default="auto", choices=("sim", "wall", "auto"),
                    help="telemetry clock of the sitl fixture (docs/sitl.md, Telemetry clock)")


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "sitl(airframe=..., speed=..., instance=..., shared=..., record=..., "
                                       "**options): options of the sitl fixture (any SitlOptions field)")


def start_sitl_handle(chosen: dict, config, tmp_path_factory) -> SitlHandle:
    """Start a SITL with the marker's options (``chosen``, consumed) and a control link."""
    opt = config.getoption
    log_dir = chosen.pop("log_dir", None) if "log_dir" in chosen else tmp_path_factory.mktemp("sitl-logs")
    log_dir = Path(log_dir) if log_dir else None
    key_file = chosen.pop("signing_key", None)
    if key_file is True:
        from autopilot.mavlink.signing import KEY_BYTES, write_key
        key_file = tmp_path_factory.mktemp("sitl-key") / "vehicle.key"
        write_key(key_file, os.urandom(KEY_BYTES))
    record = chosen.pop("record", None)
    if record is True:
        record = tmp_path_factory.mktemp("sitl-record") / "truth.csv"
    control = free_udp_port()
    options = SitlOptions(
        airframe=chosen.pop("airframe", opt("--sitl-airframe")),
        speed=str(chosen.pop("speed", opt("--sitl-speed"))),
        instance=chosen.pop("instance", opt("--sitl-instance")),
        telemetry_clock=chosen.pop("telemetry_clock", opt("--sitl-telemetry-clock")),
        state_source=chosen.pop("state_source", opt("--sitl-state-source")),
        pin_cpu=chosen.pop("pin_cpu", "none"),
        log_dir=log_dir, hil_port=0, gcs_port=free_udp_port(), api_port=free_udp_port(),
        gcs_local_port=0, api_local_port=0, signing_key=key_file, record=record,
        **{**chosen, "gcs": [*chosen.get("gcs", []), f"127.0.0.1:{control}"]})
    runner = Sitl(options)
    endpoints = runner.start()
    try:
        key = None
        if key_file:
            from autopilot.mavlink.signing import load_key
            key = load_key(key_file)
        return SitlHandle(endpoints.api_url, endpoints.gcs_url, log_dir, endpoints, runner, key,
                          control_port=control, record=Path(record) if record else None)
    except BaseException:
        runner.stop()
        raise


class SitlPool:
    """The session's shared vehicles, one per set of options; see :func:`sitl_pool`."""

    def __init__(self, config, tmp_path_factory):
        self._config, self._tmp = config, tmp_path_factory
        self.handles: dict[tuple, SitlHandle] = {}      # least recently used first

    def get(self, **options) -> SitlHandle:
        key = tuple(sorted((k, repr(v)) for k, v in options.items()))
        handle = self.handles.pop(key, None)
        if handle is not None and handle.sitl.poll() is not None:
            handle.sitl.stop()
            handle = None
        if handle is None:
            while len(self.handles) >= POOL_SIZE:
                self.handles.pop(next(iter(self.handles))).sitl.stop()
            handle = start_sitl_handle(dict(options), self._config, self._tmp)
        else:
            handle.sitl.resume()
        self.handles[key] = handle
        handle.reset(force=True, restore_params=True)
        return handle

    def pause(self) -> None:
        """Every vehicle paused until its next test (no CPU while idle)."""
        for handle in self.handles.values():
            handle.sitl.pause()

    def stop(self) -> None:
        for handle in self.handles.values():
            handle.sitl.stop()
        self.handles.clear()


_POOL = pytest.StashKey[SitlPool]()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item, nextitem):
    """After each test (its fixtures torn down), the shared vehicles pause until they are
    asked for again: a vehicle that waits for its next test does not simulate meanwhile."""
    yield
    pool = item.config.stash.get(_POOL, None)
    if pool is not None:
        pool.pause()


@pytest.fixture(scope="session")
def sitl_pool(request, tmp_path_factory):
    """The session's shared vehicles, one per set of options (``shared=True``); all stopped at
    the end. ``sitl_pool(**options)`` is a vehicle with those options, reset (forced disarm,
    parameters restored) and ready to arm; one whose processes died is started again. Between
    tests each is paused (:meth:`Sitl.pause`)."""
    pool = SitlPool(request.config, tmp_path_factory)
    request.config.stash[_POOL] = pool
    yield pool.get
    del request.config.stash[_POOL]
    pool.stop()


@pytest.fixture
def sitl(request, tmp_path_factory):
    marker = request.node.get_closest_marker("sitl")
    chosen = dict(marker.kwargs) if marker else {}
    if chosen.pop("shared", False):
        yield request.getfixturevalue("sitl_pool")(**chosen)
        return
    handle = start_sitl_handle(chosen, request.config, tmp_path_factory)
    try:
        yield handle
    finally:
        handle.sitl.stop()
