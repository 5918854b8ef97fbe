"""The soak: the two SITL processes at --speed max for a long time under three ground stations
(run by hand, not a test; it occupies the machine).

    nice -n 10 .venv/bin/python benchmarks/soak.py [--minutes 60] [--airframe starmac]
                                                   [--rate-hz 500] [--signing] [--out DIR]

Three clients connect, each on its own link:

* **missions** (pymavlink on the GCS link): uploads a mission (takeoff to 5 m, two
  waypoints 10 m apart, return to launch), arms, starts it, waits for the landing and the
  automatic disarm, and again, for the whole run;
* **listener** (the API link): receives every datagram and checks the vehicle's frame
  sequence numbers (frames lost or reordered on the way to a client);
* **chatter** (an extra ``--gcs`` link): sends PING at ``--rate-hz`` wall-clock Hz and a
  PARAM_REQUEST_READ every tenth, and counts the answers.

With ``--signing`` the vehicle has a key, the GCS and extra links require signing (the
mission and chatter clients sign with pymavlink), the API link accepts.

Reported: resident memory (VmRSS) of both processes after the first mission and at the end;
the .tlog read back: every record whole, the vehicle's own frames with no lost or reordered
sequence number, the clients' frames per sender; the simulator's steps and re-sends (a
re-send is an answer missing for 100 ms: a late or lost control step); missions flown and
failed; the chatter's answers; the links' rejection counters.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import socket
import struct
import sys
import threading
import time
from pathlib import Path

from pymavlink import mavutil

from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.dialect import use_dialect
from autopilot.mavlink.signing import KEY_BYTES, load_key, write_key
from gcs_tools.launcher import Sitl, SitlOptions, free_udp_port

VEHICLE = (1, 1)
CHATTER = (254, 191)
HOLD_ALT_M = 5.0


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Missions(threading.Thread):
    """The mission client: upload, arm, start, wait for the automatic disarm; repeat."""

    def __init__(self, port: int, key: bytes | None, stop: threading.Event):
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="sectorpilot",
                                               source_system=255, source_component=190)
        if key is not None:
            self.conn.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=None)
        self.stop_event = stop
        self.flown = self.failed = 0
        self.sim_time_s = 0.0
        self.first_done = threading.Event()
        self.failures: list[str] = []
        self.security: dict[str, dict] = {}
        self.texts: collections.deque[str] = collections.deque(maxlen=5)
        self.last: dict[str, object] = {}

    def recv(self, kind, timeout_s: float, condition=lambda m: True):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not self.stop_event.is_set():
            m = self.conn.recv_match(blocking=True, timeout=0.2)
            if m is None:
                continue
            t = m.get_type()
            if t in ("HEARTBEAT", "EXTENDED_SYS_STATE", "MISSION_CURRENT") and m.get_srcComponent() == 1:
                self.last[t] = m
            elif t == "STATUSTEXT":
                self.texts.append(f"{self.sim_time_s:.1f} s: {m.text}")
            if t == "ATTITUDE":
                self.sim_time_s = m.time_boot_ms / 1000.0
            elif t == "LINK_SECURITY_STATUS":
                self.security[m.link_name] = {k: getattr(m, k) for k in (
                    "policy", "signed_accepted", "unsigned_accepted", "unsigned_dropped",
                    "bad_signature", "replayed", "bad_crc")}
            if t in kind and m.get_srcSystem() == VEHICLE[0] and condition(m):
                return m
        raise TimeoutError(f"no {kind} within {timeout_s} s")

    def command(self, cmd: int, *params: float) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(*VEHICLE, cmd, 0, *p)
        return self.recv(["COMMAND_ACK"], 10, lambda m: m.command == cmd).result

    def upload(self) -> None:
        lat0, lon0 = 47.397742, 8.545594
        dlat = math.degrees(10.0 / 6378137.0)
        dlon = dlat / math.cos(math.radians(lat0))
        items = [(mav.MAV_CMD_NAV_TAKEOFF, lat0, lon0),
                 (mav.MAV_CMD_NAV_WAYPOINT, lat0 + dlat, lon0),
                 (mav.MAV_CMD_NAV_WAYPOINT, lat0 + dlat, lon0 + dlon),
                 (mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0)]
        self.conn.mav.mission_count_send(*VEHICLE, len(items), 0)
        while True:
            m = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 10)
            if m.get_type() == "MISSION_ACK":
                if m.type != mav.MAV_MISSION_ACCEPTED:
                    raise RuntimeError(f"mission refused: {m}")
                return
            cmd, lat, lon = items[m.seq]
            self.conn.mav.mission_item_int_send(
                *VEHICLE, m.seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, 0, 1, 0, 1.0, 0, math.nan,
                int(lat * 1e7), int(lon * 1e7), HOLD_ALT_M, 0)

    def fly_once(self) -> None:
        """Mission mode first, then arm: armed on the ground in Mission, the vehicle takes off
        by itself. (Arming first, a client that lags more than COM_DISARM_PRFLT (10 s of
        simulation time, 0.3 s of wall time at 30x) behind the telemetry starts the
        mission on a vehicle that has disarmed meanwhile, as PX4 does.)"""
        self.upload()
        if self.command(mav.MAV_CMD_MISSION_START, 0, 0) != mav.MAV_RESULT_ACCEPTED:
            raise RuntimeError("mission start refused")
        if self.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) != mav.MAV_RESULT_ACCEPTED:
            raise RuntimeError("arming refused")
        self.recv(["EXTENDED_SYS_STATE"], 30, lambda m: m.landed_state == mav.MAV_LANDED_STATE_IN_AIR)
        self.recv(["HEARTBEAT"], 120, lambda m: not m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)

    def run(self) -> None:
        try:
            self.recv(["HEARTBEAT"], 30)
        except TimeoutError as exc:
            self.failures.append(str(exc))
            return
        while not self.stop_event.is_set():
            try:
                self.fly_once()
                self.flown += 1
                self.first_done.set()
            except (TimeoutError, RuntimeError) as exc:
                if self.stop_event.is_set():
                    return
                self.failed += 1
                hb, ext, cur = (self.last.get(k) for k in ("HEARTBEAT", "EXTENDED_SYS_STATE", "MISSION_CURRENT"))
                self.failures.append(
                    f"mission {self.flown + self.failed} at {self.sim_time_s:.1f} s: {exc}; mode "
                    f"0x{getattr(hb, 'custom_mode', 0):08x} base {getattr(hb, 'base_mode', 0)}, landed "
                    f"{getattr(ext, 'landed_state', None)}, mission item {getattr(cur, 'seq', None)} "
                    f"state {getattr(cur, 'mission_state', None)}; STATUSTEXT {list(self.texts)}")
                self.command(mav.MAV_CMD_NAV_LAND)
                try:
                    self.recv(["HEARTBEAT"], 120, lambda m: not m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                except TimeoutError:
                    pass


class Listener(threading.Thread):
    """Every datagram of one link: the vehicle's frames' sequence numbers, without decoding."""

    def __init__(self, port: int, stop: threading.Event):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.2)
        self.stop_event = stop
        self.frames = self.lost = self.reordered = 0
        self._last = None

    def run(self) -> None:
        while not self.stop_event.is_set():
            try:
                data = self.sock.recv(65535)
            except (socket.timeout, OSError):
                continue
            i = 0
            while i + 12 <= len(data) and data[i] == 0xFD:
                seq, sysid, compid = data[i + 4], data[i + 5], data[i + 6]
                if (sysid, compid) == VEHICLE:
                    self.frames += 1
                    if self._last is not None:
                        gap = (seq - self._last - 1) & 0xFF
                        if gap > 200:
                            self.reordered += 1
                        else:
                            self.lost += gap
                    self._last = seq
                i += 12 + data[i + 1] + (13 if data[i + 2] & 1 else 0)


class Chatter(threading.Thread):
    """A client on an extra link sending PING at a high rate (and a PARAM_REQUEST_READ every
    tenth); answers counted."""

    def __init__(self, port: int, rate_hz: float, key: bytes | None, stop: threading.Event):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.sock.bind(("127.0.0.1", port))
        self.sock.setblocking(False)
        self.mav = mav.MAVLink(None, srcSystem=CHATTER[0], srcComponent=CHATTER[1])
        if key is not None:
            self.mav.signing.secret_key, self.mav.signing.sign_outgoing = key, True
            self.mav.signing.link_id = 9
            self.mav.signing.timestamp = int((time.time() - 1420070400) * 1e5)
        self.parser = mav.MAVLink(None)
        self.parser.robust_parsing = True
        self.period_s = 1.0 / rate_hz
        self.stop_event = stop
        self.sent = self.pings = self.params = 0
        self.vehicle = None

    def run(self) -> None:
        next_s = time.monotonic()
        while not self.stop_event.is_set():
            self._drain()
            if self.vehicle is None:
                time.sleep(0.01)
                continue
            now = time.monotonic()
            if now < next_s:
                time.sleep(min(next_s - now, 0.002))
                continue
            next_s += self.period_s
            if next_s < now - 1.0:
                next_s = now                            # fell behind: no burst
            self.sent += 1
            msg = mav.MAVLink_ping_message(self.sent, self.sent & 0xFFFFFFFF, 0, 0)
            frames = [msg.pack(self.mav)]
            self.mav.seq = (self.mav.seq + 1) & 0xFF
            if self.sent % 10 == 0:
                frames.append(mav.MAVLink_param_request_read_message(*VEHICLE, b"MPC_XY_CRUISE", -1)
                              .pack(self.mav))
                self.mav.seq = (self.mav.seq + 1) & 0xFF
            try:
                self.sock.sendto(b"".join(frames), self.vehicle)
            except OSError:
                pass

    def _drain(self) -> None:
        while True:
            try:
                data, address = self.sock.recvfrom(65535)
            except (BlockingIOError, OSError):
                return
            self.vehicle = address
            if b"\xfd" not in data:
                continue
            # only look for the answers: PING (id 4) and PARAM_VALUE (22) frames
            i = 0
            while i + 12 <= len(data) and data[i] == 0xFD:
                end = i + 12 + data[i + 1] + (13 if data[i + 2] & 1 else 0)
                msgid = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16
                if msgid == mav.MAVLINK_MSG_ID_PING:
                    self.pings += 1
                elif msgid == mav.MAVLINK_MSG_ID_PARAM_VALUE:
                    self.params += 1
                i = end


def read_tlog(path: Path) -> dict:
    """Every record whole; the vehicle's frames' sequence numbers and timestamps in order;
    the clients' frames per sender (a gap: frames that never reached the vehicle; a jump
    back of more than 200 in the 8-bit sequence is counted as ``reordered``, which a burst
    of more than 200 lost frames also looks like). The chatter's PINGs carry a 32-bit
    sequence: ``chatter_pings`` counts exactly the ones missing and out of order."""
    data = path.read_bytes()
    i, records, torn = 0, 0, False
    vehicle = {"frames": 0, "lost": 0, "reordered": 0, "time_backwards": 0}
    senders: dict[tuple[int, int], dict] = {}
    last_seq: dict[tuple[int, int], int] = {}
    last_stamp = 0
    pings = {"logged": 0, "missing": 0, "out_of_order": 0}
    ping_max = 0
    while i < len(data):
        if i + 20 > len(data) or data[i + 8] != 0xFD:
            torn = True
            break
        (stamp,) = struct.unpack_from(">Q", data, i)
        f = i + 8
        end = f + 12 + data[f + 1] + (13 if data[f + 2] & 1 else 0)
        if end > len(data):
            torn = True
            break
        seq, source = data[f + 4], (data[f + 5], data[f + 6])
        stats = vehicle if source == VEHICLE else senders.setdefault(source, {"frames": 0, "lost": 0,
                                                                               "reordered": 0})
        stats["frames"] += 1
        if source in last_seq:
            gap = (seq - last_seq[source] - 1) & 0xFF
            if gap > 200:
                stats["reordered"] += 1
            else:
                stats["lost"] += gap
        last_seq[source] = seq
        if source == VEHICLE:
            if stamp < last_stamp:
                vehicle["time_backwards"] += 1
            last_stamp = stamp
        elif source == CHATTER and data[f + 7] == mav.MAVLINK_MSG_ID_PING and not data[f + 8] | data[f + 9]:
            payload = data[f + 10:f + 10 + data[f + 1]].ljust(12, b"\0")
            (ping_seq,) = struct.unpack_from("<I", payload, 8)
            pings["logged"] += 1
            if ping_seq < ping_max:
                pings["out_of_order"] += 1
            else:
                pings["missing"] += ping_seq - ping_max - 1
                ping_max = ping_seq
        records += 1
        i = end
    # and pymavlink reads the last part back (all of it would take minutes)
    tail = pymavlink_tail(path, data, 20000)
    return {"bytes": len(data), "records": records, "torn_tail": torn, "vehicle": vehicle,
            "senders": {f"{s[0]}/{s[1]}": v for s, v in senders.items()}, "chatter_pings": pings,
            "pymavlink_tail": tail}


def pymavlink_tail(path: Path, data: bytes, n: int) -> dict:
    offsets, i = [], 0
    while i + 20 <= len(data) and data[i + 8] == 0xFD:
        offsets.append(i)
        i += 8 + 12 + data[i + 9] + (13 if data[i + 10] & 1 else 0)
    start = offsets[-n] if len(offsets) > n else 0
    tail = path.with_suffix(".tail.tlog")
    tail.write_bytes(data[start:])
    log = mavutil.mavlink_connection(str(tail), dialect="sectorpilot")
    count = bad = 0
    while (m := log.recv_msg()) is not None:
        count += 1
        bad += m.get_type() == "BAD_DATA"
    tail.unlink()
    return {"messages": count, "bad_data": bad}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=60.0, help="wall-clock duration (default 60)")
    p.add_argument("--airframe", default="starmac")
    p.add_argument("--rate-hz", type=float, default=500.0, help="the chatter's PING rate, wall Hz")
    p.add_argument("--signing", action="store_true", help="a key; GCS and extra links require signing")
    p.add_argument("--out", type=Path, default=Path("soak-out"), help="the .tlog and the summary go here")
    p.add_argument("--read-tlog", type=Path, metavar="TLOG", help="only read back this soak's .tlog")
    args = p.parse_args(argv)
    use_dialect(make_current=False)
    if args.read_tlog:
        print(json.dumps(read_tlog(args.read_tlog), indent=2))
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    key, key_file = None, None
    if args.signing:
        key_file = args.out / "vehicle.key"
        if not key_file.exists():
            write_key(key_file, os.urandom(KEY_BYTES))
        key = load_key(key_file)
    chatter_port = free_udp_port()
    options = SitlOptions(airframe=args.airframe, speed="max", log_dir=args.out, hil_port=0,
                          gcs_port=free_udp_port(), api_port=free_udp_port(), gcs_local_port=0,
                          api_local_port=0, gcs=[f"127.0.0.1:{chatter_port}"], signing_key=key_file)
    stop = threading.Event()
    sitl = Sitl(options)
    ep = sitl.start()
    sim_pid, ap_pid = sitl.sim.proc.pid, sitl.autopilot.proc.pid
    missions = Missions(ep.gcs_remote[1], key, stop)
    listener = Listener(ep.api_remote[1], stop)
    chatter = Chatter(chatter_port, args.rate_hz, key, stop)
    for t in (listener, chatter, missions):
        t.start()
    started = time.monotonic()
    summary: dict = {"command": " ".join(sys.argv), "airframe": args.airframe, "signing": args.signing,
                     "rate_hz": args.rate_hz}
    try:
        if not missions.first_done.wait(300):
            raise SystemExit(f"soak: the first mission did not finish: {missions.failures}")
        rss0 = {"sim": rss_kib(sim_pid), "autopilot": rss_kib(ap_pid)}
        warm_s, sim0 = time.monotonic(), missions.sim_time_s
        summary["rss_after_first_mission_kib"] = rss0
        end = started + args.minutes * 60.0
        samples = []
        while time.monotonic() < end:
            time.sleep(min(60.0, max(0.0, end - time.monotonic())))
            if sitl.poll():
                raise SystemExit(f"soak: {sitl.poll()}")
            sample = {"wall_s": round(time.monotonic() - started), "sim_s": round(missions.sim_time_s),
                      "rss_sim_kib": rss_kib(sim_pid), "rss_autopilot_kib": rss_kib(ap_pid),
                      "missions": missions.flown, "failed": missions.failed}
            samples.append(sample)
            print("soak: " + json.dumps(sample), flush=True)
        wall = time.monotonic() - warm_s
        summary.update({
            "wall_s": round(time.monotonic() - started, 1), "sim_s": round(missions.sim_time_s, 1),
            "speed_x": round((missions.sim_time_s - sim0) / wall, 1),
            "rss_end_kib": {"sim": rss_kib(sim_pid), "autopilot": rss_kib(ap_pid)},
            "rss_max_kib": {"sim": max([s["rss_sim_kib"] for s in samples] + [rss0["sim"]]),
                            "autopilot": max([s["rss_autopilot_kib"] for s in samples] + [rss0["autopilot"]])},
            "cpu_s": {"sim": cpu_s(sim_pid), "autopilot": cpu_s(ap_pid)},
            "missions": {"flown": missions.flown, "failed": missions.failed,
                         "failures": missions.failures[:10]},
            "listener": {"frames": listener.frames, "lost": listener.lost, "reordered": listener.reordered},
            "chatter": {"sent": chatter.sent, "pings": chatter.pings, "param_values": chatter.params},
            "links": missions.security, "samples": samples})
    finally:
        stop.set()
        sitl.stop()
    time.sleep(0.5)                                     # the children's last lines
    summary["simulator"] = [line for line in sitl.sim.tail if "stopped after" in line]
    summary["tlog"] = read_tlog(ep.tlog)
    (args.out / "soak.json").write_text(json.dumps(summary, indent=2) + "\n")
    brief = {k: v for k, v in summary.items() if k != "samples"}
    print(json.dumps(brief, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
