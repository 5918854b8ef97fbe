"""A fleet on free ports for the client tests, and a QGroundControl-style link that sees it.

``start_fleet(count, **options)`` starts ``count`` vehicles in the two fleet processes
(``python -m sim --count N``, ``python -m autopilot --count N``): every vehicle sends its
ground-station traffic to one free port (in place of 14550), its API traffic to its own
free port (in place of 14540 + I); every fleet started is stopped at teardown.
"""

from __future__ import annotations

import time

import pytest

from gcs_tools.launcher import DEFAULT_HOME, Fleet, free_udp_port, free_udp_port_range, grid_homes

from .common import M, QgcLink

HOME_SPACING_M = 10.0


@pytest.fixture
def start_fleet():
    started: list[Fleet] = []

    def start(count: int, **overrides) -> Fleet:
        from tests.sitl.conftest import sitl_options
        base = dict(count=count, api_port=free_udp_port_range(count), gcs_port=free_udp_port(),
                    homes=grid_homes(DEFAULT_HOME, count, HOME_SPACING_M))
        base.update(overrides)
        sitl = Fleet(sitl_options(**base))
        started.append(sitl)
        sitl.start()
        return sitl
    yield start
    for sitl in started:
        sitl.stop()


class FleetQgc(QgcLink):
    """A pymavlink link that behaves like QGroundControl on the one ground-station port:
    255/190, a GCS heartbeat every second; it sends to every vehicle it heard (pymavlink's
    ``udpin`` answers all its clients, as QGC's UDP link does) and keeps, per system id,
    the latest message of each type."""

    def __init__(self, port: int):
        super().__init__(port)
        self.latest: dict[int, dict[str, object]] = {}
        self.heartbeat_senders: set[tuple[int, int]] = set()

    def pump(self, timeout_s: float = 0.2):
        """One message (or None), remembered by system id and type."""
        self.heartbeat()
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if msg is None or msg.get_type() == "BAD_DATA":
            return None
        self.latest.setdefault(msg.get_srcSystem(), {})[msg.get_type()] = msg
        if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1 and msg.type != M.MAV_TYPE_GCS:
            self.heartbeat_senders.add((msg.get_srcSystem(), msg.get_srcComponent()))
        return msg

    def recv(self, kind: str, sysid: int, timeout_s: float = 5.0, condition=lambda m: True, seen=None):
        """The next ``kind`` from ``sysid`` satisfying ``condition``; every other message
        received meanwhile goes to ``seen`` (a list) if given."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.pump()
            if msg is None:
                continue
            if msg.get_type() == kind and msg.get_srcSystem() == sysid and condition(msg):
                return msg
            if seen is not None:
                seen.append(msg)
        raise AssertionError(f"no {kind} from system {sysid} within {timeout_s} s")

    def wait_for_vehicles(self, sysids, timeout_s: float = 20.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not {(s, 1) for s in sysids} <= self.heartbeat_senders:
            if time.monotonic() > deadline:
                raise AssertionError(f"heartbeats from {sorted(self.heartbeat_senders)}, "
                                     f"expected systems {sorted(sysids)}")
            self.pump()

    def command(self, sysid: int, cmd: int, *params: float, timeout_s: float = 5.0, seen=None):
        """COMMAND_LONG to ``sysid``/1 and its COMMAND_ACK from ``sysid``."""
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(sysid, 1, cmd, 0, *p)
        return self.recv("COMMAND_ACK", sysid, timeout_s, lambda m: m.command == cmd, seen)
