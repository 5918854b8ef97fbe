"""The wall telemetry clock at --speed max (docs/sitl.md, Telemetry clock): a pymavlink client
decoding every frame is sent each stream at most at its rate per wall second, so it keeps up
(no gaps in the link's sequence), while the .tlog keeps the full simulation-time rates.
Counted per simulated second (no wall-clock assertion): ATTITUDE streams at 10 Hz."""

from __future__ import annotations

from pymavlink import mavutil

from autopilot.mavlink.dialect import use_dialect
from autopilot.mavlink.telemetry import DEFAULT_RATES_HZ

SPAN_S = 20.0                       # simulated seconds counted
RATE_HZ = DEFAULT_RATES_HZ["ATTITUDE"]


def attitude_times(conn, span_s: float) -> list[float]:
    """time_boot_ms (s) of every ATTITUDE from the autopilot until ``span_s`` of simulation time."""
    times: list[float] = []
    while not times or times[-1] - times[0] < span_s:
        msg = conn.recv_match(type="ATTITUDE", blocking=True, timeout=10)
        assert msg is not None, "no ATTITUDE"
        if msg.get_srcSystem() == 1 and msg.get_srcComponent() == 1:
            times.append(msg.time_boot_ms * 1e-3)
    return times


def test_wall_clock_at_speed_max_sends_the_client_a_fraction_and_logs_every_frame(start_sitl, tmp_path):
    sitl, ep = start_sitl(speed="max", telemetry_clock="wall", log_dir=tmp_path)
    use_dialect(make_current=False)     # every frame decoded: a gap in the sequence is a lost frame
    conn = mavutil.mavlink_connection(ep.gcs_url, source_system=255, dialect="sectorpilot")
    conn.wait_heartbeat(timeout=30)
    received = attitude_times(conn, SPAN_S)
    t0, t1 = received[0], received[-1]
    # the client: at most the rate per wall second, so a small fraction of it per simulated
    # second (the simulation runs many times faster than real time at --speed max)
    assert (len(received) - 1) / (t1 - t0) < RATE_HZ / 2
    autopilot = conn.mav_count, conn.mav_loss
    assert autopilot[1] <= 0.01 * autopilot[0], f"the client fell behind: {autopilot[1]} of {autopilot[0]} lost"
    sitl.stop()

    tlog = mavutil.mavlink_connection(str(next(tmp_path.glob("*.tlog"))), dialect="sectorpilot")
    logged = []
    while (msg := tlog.recv_match(type="ATTITUDE")) is not None:
        if t0 <= msg.time_boot_ms * 1e-3 <= t1:
            logged.append(msg.time_boot_ms)
    # the log: every frame at the simulation-time rate, none twice
    assert abs(len(logged) - ((t1 - t0) * RATE_HZ + 1)) <= 1, (len(logged), t1 - t0)
    assert len(set(logged)) == len(logged)
    assert set(round(t * 1000) for t in received) <= set(logged)     # what the client got is logged
