"""``sectorpilot status``: one look at the vehicle over MAVLink (MAVSDK).

Identity, flight mode, armed, landed state, position (NED from home and
lat/lon/alt), attitude, battery, the failsafe in force with the injected
failures, and the sector-stability status of the four loops. The sector status
comes from the project's SECTOR_STABILITY_STATUS message (id 62000), the failsafe
from FAILSAFE_STATUS (62001), read on the same MAVSDK connection through
MavlinkDirect with the dialect's XML loaded (``load_custom_xml(xml_text())``):
one port, no second listener, and the messages carry the values exactly (the
NAMED_VALUE_FLOAT mirror has no k and no bound).

``--all`` lists every vehicle heard on a port instead (by default the ground-station port
14550, where every instance of a fleet sends): system id, autopilot, mode, armed, landed
state and position of each, one MAVSDK connection seeing every system.

``links`` are the vehicle's ground-station links from LINK_SECURITY_STATUS (id
62002, twice a wall second): each link's signing policy and the frames it accepted
and rejected (bad signature, replay, unsigned, bad CRC), so an attack shows.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math

from autopilot.commander.failures import Failure
from autopilot.core.stability import Status
from autopilot.mavlink.dialect import mavlink as mav
from verification.schema import LOOP_NAMES as LOOPS

from .modes import mavsdk_mode_name, mode_name
from .vehicle_link import DEFAULT_URL, add_link_args, connect, first, run_flow

SECTOR_WAIT_S = 2.0
LINK_COUNTERS = ("signed_accepted", "unsigned_accepted", "unsigned_dropped", "bad_signature",
                 "replayed", "bad_crc")
POLICY_NAMES = {0: "off", 1: "accept", 2: "require"}
LINKS_GRACE_S = 0.1
FAILSAFE_WAIT_S = 2.5           # FAILSAFE_STATUS comes at 1 Hz (and at once on a change)
ALL_URL = "udpin://0.0.0.0:14550"
ALL_LISTEN_S = 3.0              # heartbeats come at 1 Hz: three chances to be heard
ALL_FIELD_WAIT_S = 2.0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "status", help="show the vehicle's identity, mode, position, battery and sector status",
        description="Connect to the vehicle, take one look and print it: system id, autopilot, "
                    "flight mode, armed, landed state, position (NED from home, lat/lon/alt), "
                    "attitude, battery, the active failsafe and the injected failures "
                    "(FAILSAFE_STATUS) and the four loops' sector-stability status "
                    "(SECTOR_STABILITY_STATUS).")
    add_link_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--all", action="store_true",
                   help=f"list every vehicle heard on the port (default --connect {ALL_URL}, the "
                        "ground-station port every instance sends to) within --listen")
    p.add_argument("--listen", type=float, default=ALL_LISTEN_S, metavar="S",
                   help="with --all: how long to listen for vehicles (default %(default)g s)")
    p.set_defaults(run=run)


def _num(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


UNKNOWN_VOLTAGE_V = 65.535
"""MAVLink's unknown cell voltage (UINT16_MAX mV), which MAVSDK passes on as a number."""


def _known(value, ok) -> float | None:
    """A battery value, None for MAVLink's unknown (the vehicle has no battery report yet)."""
    value = _num(value)
    return value if value is not None and ok(value) else None


def _enum_key(enum: str, value) -> str:
    """A dialect enum value as a lower-case key without the enum's prefix (its number if unknown)."""
    entry = mav.enums[enum].get(int(value))
    return entry.name[len(enum) + 1:].lower() if entry is not None else str(int(value))


def failsafe_summary(f: dict) -> dict:
    """FAILSAFE_STATUS fields -> the tools' JSON: names instead of numbers."""
    conditions = int(f["conditions"])
    delayed = int(f["delayed_action"])
    count = int(f["failure_count"])
    shown = min(count, len(f["failure_unit"]))
    return {
        "action": _enum_key("FAILSAFE_ACTION", f["action"]),
        "delayed_action": _enum_key("FAILSAFE_ACTION", delayed) if delayed else None,
        "delay_s": _num(f["delay"]) if delayed else None,
        "cause": _enum_key("FAILSAFE_CAUSE", f["cause"]),
        "conditions": [_enum_key("FAILSAFE_CONDITION", bit) for bit in sorted(mav.enums["FAILSAFE_CONDITION"])
                       if bit & conditions and bit & (bit - 1) == 0],     # the bits (not ENUM_END)
        "user_mode": mode_name(int(f["user_custom_mode"])),
        "user_takeover": bool(f["user_takeover"]),
        "failures": [Failure(int(f["failure_unit"][i]), int(f["failure_type"][i]),
                             int(f["failure_instance"][i])).label for i in range(shown)]
                    + ([f"... {count - shown} more"] if count > shown else []),
    }


def _failures_text(failures: list | None) -> str:
    if failures is None:
        return "not reported"
    return ", ".join(failures) if failures else "none injected"


def failsafe_line(fs: dict | None) -> str:
    """One line for people: the action in force and why (or none)."""
    if fs is None:
        return "not reported (no FAILSAFE_STATUS from the vehicle)"
    why = fs["cause"].replace("_", " ")
    if fs["delayed_action"]:
        what = f"hold, then {fs['delayed_action']} in {fs['delay_s']:.0f} s ({why})"
    elif fs["action"] in ("none", "warn"):
        what = "none" if fs["action"] == "none" else f"warning ({why})"
    else:
        what = f"{fs['action']} ({why})"
    if fs["user_takeover"]:
        what += ", taken over by the user"
    if fs["conditions"]:
        what += f"; conditions: {', '.join(fs['conditions'])}"
    if fs["action"] not in ("none", "warn"):
        what += f"; user mode {fs['user_mode']}"
    return what


async def read_failsafe(direct, system_id: int, wait_s: float) -> dict | None:
    """The next FAILSAFE_STATUS of ``system_id`` (summarised), or None within ``wait_s``."""
    async def get():
        async for msg in direct.subscribe_message("FAILSAFE_STATUS"):
            if msg.system_id == system_id:
                return failsafe_summary(json.loads(msg.fields_json))
    try:
        return await asyncio.wait_for(get(), wait_s)
    except asyncio.TimeoutError:
        return None


async def read_sector(vehicle, wait_s: float, direct=None) -> dict:
    direct = direct or await vehicle.mavlink_direct()
    loops: dict[str, dict] = {}

    async def collect():
        async for msg in direct.subscribe_message("SECTOR_STABILITY_STATUS"):
            if msg.system_id != vehicle.system_id:
                continue
            f = json.loads(msg.fields_json)
            i = int(f["loop"])
            name = LOOPS[i] if 0 <= i < len(LOOPS) else f"loop_{i}"
            st = int(f["status"])
            loops[name] = {"k": f.get("k"), "a": f.get("a"), "bound": f.get("bound"),
                           "margin": f.get("margin"), "a_windowed": f.get("a_windowed"),
                           "input_energy": f.get("input_energy"),
                           "status": Status.key_of(st),
                           "time_boot_ms": f.get("time_boot_ms")}
            if len(loops) >= len(LOOPS):
                return
    try:
        await asyncio.wait_for(collect(), wait_s)
    except asyncio.TimeoutError:
        pass
    return {name: loops[name] for name in LOOPS if name in loops}


async def read_links(vehicle, direct, wait_s: float) -> dict:
    """Each link's LINK_SECURITY_STATUS, by link name: the vehicle reports every link together
    twice a (wall) second, so the first report and :data:`LINKS_GRACE_S` after it."""
    from autopilot.mavlink.dialect import mavlink as mav

    links: dict[str, dict] = {}
    flags = {"key_set": mav.LINK_SECURITY_FLAGS_KEY_SET,
             "signing_outgoing": mav.LINK_SECURITY_FLAGS_SIGNING_OUTGOING,
             "exposed": mav.LINK_SECURITY_FLAGS_EXPOSED}

    async def collect():
        async for msg in direct.subscribe_message("LINK_SECURITY_STATUS"):
            if msg.system_id != vehicle.system_id:
                continue
            f = json.loads(msg.fields_json)
            link_id, flag_bits = int(f["link_id"]), int(f["flags"])
            links[str(f["link_name"]) or f"link{link_id}"] = {
                "link_id": link_id, "policy": POLICY_NAMES.get(int(f["policy"]), str(f["policy"])),
                **{name: bool(flag_bits & bit) for name, bit in flags.items()},
                **{name: int(f[name]) for name in LINK_COUNTERS}}
    task = asyncio.ensure_future(collect())
    deadline = asyncio.get_running_loop().time() + wait_s
    while not links and asyncio.get_running_loop().time() < deadline:
        await asyncio.sleep(0.02)
    if links:
        await asyncio.sleep(LINKS_GRACE_S)
    task.cancel()
    with contextlib.suppress(asyncio.CancelledError):
        await task
    return dict(sorted(links.items(), key=lambda item: item[1]["link_id"]))


async def snapshot(vehicle, timeout_s: float) -> dict:
    t = vehicle.telemetry
    direct = await vehicle.mavlink_direct()
    links = asyncio.ensure_future(read_links(vehicle, direct, SECTOR_WAIT_S))
    (mode, armed, landed, pv, pos, home, att, battery) = await asyncio.gather(
        first(t.subscribe_flight_mode(), timeout_s, "flight mode (HEARTBEAT)"),
        first(t.subscribe_armed(), timeout_s, "armed state (HEARTBEAT)"),
        first(t.subscribe_landed_state(), timeout_s, "landed state (EXTENDED_SYS_STATE)"),
        first(t.subscribe_position_velocity_ned(), timeout_s, "local position (LOCAL_POSITION_NED)"),
        first(t.subscribe_position(), timeout_s, "position (GLOBAL_POSITION_INT)"),
        first(t.subscribe_home(), timeout_s, "home (HOME_POSITION)"),
        first(t.subscribe_attitude_euler(), timeout_s, "attitude (ATTITUDE)"),
        first(t.subscribe_battery(), timeout_s, "battery (BATTERY_STATUS)"))
    autopilot = await vehicle.system.autopilot_type()
    sector, failsafe = await asyncio.gather(read_sector(vehicle, SECTOR_WAIT_S, direct),
                                            read_failsafe(direct, vehicle.system_id, FAILSAFE_WAIT_S))
    p, v = pv.position, pv.velocity
    return {
        "connect": vehicle.url,
        "system_id": vehicle.system_id,
        "autopilot": autopilot.name,
        "flight_mode": mavsdk_mode_name(mode),
        "armed": bool(armed),
        "landed_state": landed.name,
        "position_ned": {"north_m": _num(p.north_m), "east_m": _num(p.east_m), "down_m": _num(p.down_m)},
        "velocity_ned": {"north_m_s": _num(v.north_m_s), "east_m_s": _num(v.east_m_s),
                         "down_m_s": _num(v.down_m_s)},
        "global": {"lat_deg": _num(pos.latitude_deg), "lon_deg": _num(pos.longitude_deg),
                   "alt_amsl_m": _num(pos.absolute_altitude_m),
                   "alt_rel_m": _num(pos.relative_altitude_m)},
        "home": {"lat_deg": _num(home.latitude_deg), "lon_deg": _num(home.longitude_deg),
                 "alt_amsl_m": _num(home.absolute_altitude_m)},
        "attitude_deg": {"roll": _num(att.roll_deg), "pitch": _num(att.pitch_deg), "yaw": _num(att.yaw_deg)},
        "battery": {"voltage_v": _known(battery.voltage_v, lambda v: v < UNKNOWN_VOLTAGE_V),
                    "remaining_percent": _known(battery.remaining_percent, lambda v: v >= 0.0)},
        "failsafe": failsafe,
        "failures": failsafe["failures"] if failsafe is not None else None,
        "sector": sector,
        "links": await links,
    }


def _f(value, fmt: str = ".3f") -> str:
    return "-" if value is None else format(value, fmt)


def human(s: dict) -> str:
    p, g, a, b = s["position_ned"], s["global"], s["attitude_deg"], s["battery"]
    lines = [
        f"vehicle      system {s['system_id']}, autopilot {s['autopilot']} ({s['connect']})",
        f"mode         {s['flight_mode']}, {'armed' if s['armed'] else 'disarmed'}, {s['landed_state']}",
        f"position     N {_f(p['north_m'], '.2f')}  E {_f(p['east_m'], '.2f')}  D {_f(p['down_m'], '.2f')} m "
        f"from home",
        f"global       {_f(g['lat_deg'], '.7f')}, {_f(g['lon_deg'], '.7f')}, "
        f"{_f(g['alt_amsl_m'], '.2f')} m AMSL ({_f(g['alt_rel_m'], '.2f')} m above home)",
        f"attitude     roll {_f(a['roll'], '.1f')}  pitch {_f(a['pitch'], '.1f')}  yaw {_f(a['yaw'], '.1f')} deg",
        f"battery      {_f(b['voltage_v'], '.2f')} V, {_f(b['remaining_percent'], '.0f')} %",
        f"failsafe     {failsafe_line(s['failsafe'])}",
        f"failures     {_failures_text(s['failures'])}",
    ]
    if not s["sector"]:
        lines.append("sector       not reported (no SECTOR_STABILITY_STATUS from the vehicle)")
    else:
        lines.append(f"sector       {'loop':<18}{'k':>9}{'a':>11}{'bound':>10}{'margin':>9}  status")
        for name, r in s["sector"].items():
            lines.append(f"             {name:<18}{_f(r['k'], '.4g'):>9}{_f(r['a'], '.4g'):>11}"
                         f"{_f(r['bound'], '.4g'):>10}{_f(r['margin'], '.3f'):>9}  {r['status']}")
    if not s["links"]:
        lines.append("links        not reported (no LINK_SECURITY_STATUS from the vehicle)")
    else:
        lines.append(f"links        {'link':<8}{'signing':<9}{'signed':>8}{'unsigned':>9}"
                     f"{'dropped':>9}{'bad sig':>9}{'replay':>8}{'bad CRC':>9}")
        for name, r in s["links"].items():
            lines.append(f"             {name:<8}{r['policy']:<9}{r['signed_accepted']:>8}"
                         f"{r['unsigned_accepted']:>9}{r['unsigned_dropped']:>9}"
                         f"{r['bad_signature']:>9}{r['replayed']:>8}{r['bad_crc']:>9}"
                         + ("  (reachable from other machines)" if r["exposed"] else ""))
    return "\n".join(lines)


async def fleet_snapshot(url: str, listen_s: float) -> list[dict]:
    """Every autopilot heard on ``url`` within ``listen_s``: one dict each, by system id."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.exceptions import MavsdkConnectionError
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    from .cli import UsageError
    from .vehicle_link import VehicleError, _quiet_mavsdk

    _quiet_mavsdk()
    async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as sdk:
        try:
            await sdk.add_any_connection(url)
        except MavsdkConnectionError as exc:
            raise UsageError(f"cannot open {url}: {exc}") from None
        await asyncio.sleep(listen_s)
        systems = [system for system in await sdk.get_systems() if await system.has_autopilot()]

        async def one(system) -> dict:
            t = TelemetryAsync(system)

            async def get(stream, what):
                try:
                    return await first(stream, ALL_FIELD_WAIT_S, what)
                except VehicleError:
                    return None
            mode, armed, landed, pos = await asyncio.gather(
                get(t.subscribe_flight_mode(), "mode"), get(t.subscribe_armed(), "armed"),
                get(t.subscribe_landed_state(), "landed"), get(t.subscribe_position(), "position"))
            return {
                "system_id": await system.get_system_id(),
                "autopilot": (await system.autopilot_type()).name,
                "connected": bool(await system.is_connected()),
                "flight_mode": mavsdk_mode_name(mode) if mode is not None else None,
                "armed": None if armed is None else bool(armed),
                "landed_state": landed.name if landed is not None else None,
                "global": None if pos is None else {
                    "lat_deg": _num(pos.latitude_deg), "lon_deg": _num(pos.longitude_deg),
                    "alt_amsl_m": _num(pos.absolute_altitude_m), "alt_rel_m": _num(pos.relative_altitude_m)},
            }
        found = await asyncio.gather(*(one(system) for system in systems))
    return sorted(found, key=lambda v: v["system_id"])


def fleet_human(url: str, vehicles: list[dict]) -> str:
    lines = [f"{len(vehicles)} vehicle{'s' if len(vehicles) != 1 else ''} on {url}"]
    if vehicles:
        lines.append(f"  {'sysid':>5}  {'autopilot':<22}{'mode':<10}{'armed':<9}{'landed':<12}position")
    for v in vehicles:
        g = v["global"]
        where = "-" if g is None else (f"{_f(g['lat_deg'], '.7f')}, {_f(g['lon_deg'], '.7f')}, "
                                       f"{_f(g['alt_amsl_m'], '.1f')} m AMSL")
        armed = "-" if v["armed"] is None else ("armed" if v["armed"] else "disarmed")
        lines.append(f"  {v['system_id']:>5}  {v['autopilot']:<22}{v['flight_mode'] or '-':<10}"
                     f"{armed:<9}{(v['landed_state'] or '-').lower():<12}{where}")
    return "\n".join(lines)


def run_all(args: argparse.Namespace) -> int:
    from .cli import UsageError
    if not (math.isfinite(args.listen) and args.listen > 0):
        raise UsageError(f"--listen must be a positive number of seconds, not {args.listen:g}")
    url = args.connect if args.connect != DEFAULT_URL else ALL_URL

    async def flow():
        vehicles = await fleet_snapshot(url, args.listen)
        print(json.dumps({"connect": url, "vehicles": vehicles}, indent=2) if args.json
              else fleet_human(url, vehicles))
        return 0 if vehicles else 1
    return run_flow(flow(), "status")


def run(args: argparse.Namespace) -> int:
    if args.all:
        return run_all(args)

    async def flow():
        async with connect(args.connect, args.timeout) as vehicle:
            s = await snapshot(vehicle, args.timeout)
        print(json.dumps(s, indent=2) if args.json else human(s))
        return 0
    return run_flow(flow(), "status")
