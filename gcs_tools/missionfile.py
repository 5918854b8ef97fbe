"""Mission files: QGroundControl ``.plan`` (JSON) and MAVLink ``QGC WPL 110`` waypoint files.

Both become a list of :class:`Item` (one MISSION_ITEM_INT each, commands and frames passed
through unchanged; x, y in degrees for global frames, metres for local frames, plain
params otherwise) and back. Malformed files raise :class:`MissionFileError` with the file
and the reason in one line.

WPL files and the home row: ArduPilot writes its home position as row 0 (seq 0,
current 1); PX4 and this vehicle store row 0 as mission item 0. :func:`drop_home_row`
removes row 0 when it looks like an ArduPilot home row: seq 0, current 1, a
NAV_WAYPOINT in the global frame (0) within 1 m (horizontally) of the vehicle's home.
``sectorpilot mission`` applies it unless ``--wpl-home keep`` (``skip`` always drops
row 0). Files written by ``mission download`` have no home row and ``current`` 0.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

GLOBAL_FRAMES = {0, 3, 5, 6, 10, 11}      # x, y: lat/lon (degE7 on the wire)
LOCAL_FRAMES = {1, 7, 8, 9}               # x, y: metres (m * 1e4 on the wire)
NAV_WAYPOINT, NAV_RETURN_TO_LAUNCH, NAV_LAND, NAV_TAKEOFF = 16, 20, 21, 22
WPL_HEADER = "QGC WPL 110"


class MissionFileError(ValueError):
    """A mission file that cannot be read, with the file and the reason."""


@dataclass
class Item:
    frame: int
    command: int
    params: tuple[float, float, float, float]
    x: float
    y: float
    z: float
    autocontinue: bool = True
    current: int = 0

    def to_raw(self, seq: int):
        from mavsdk.plugins.mission_raw import MissionItem

        def wire(v: float, scale: float) -> int:
            return round(v * scale) if math.isfinite(v) else 0
        scale = 1e7 if self.frame in GLOBAL_FRAMES else 1e4 if self.frame in LOCAL_FRAMES else 1.0
        return MissionItem(seq, self.frame, self.command, 1 if seq == 0 else 0, int(self.autocontinue),
                           *self.params, wire(self.x, scale), wire(self.y, scale), self.z, 0)

    @classmethod
    def from_raw(cls, raw) -> "Item":
        scale = 1e7 if raw.frame in GLOBAL_FRAMES else 1e4 if raw.frame in LOCAL_FRAMES else 1.0
        return cls(raw.frame, raw.command, (raw.param1, raw.param2, raw.param3, raw.param4),
                   raw.x / scale, raw.y / scale, raw.z, bool(raw.autocontinue))

    @property
    def ends_on_ground(self) -> bool:
        return self.command in (NAV_LAND, NAV_RETURN_TO_LAUNCH)


def _number(value, where: str) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MissionFileError(f"{where}: not a number: {value!r}")
    return float(value)


def _int(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise MissionFileError(f"{where}: not a non-negative integer: {value!r}")
    return value


def parse_plan(text: str, source: str) -> list[Item]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionFileError(f"{source}: not JSON: {exc.msg} (line {exc.lineno})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("mission"), dict):
        raise MissionFileError(f"{source}: not a QGroundControl plan (no \"mission\" object)")
    raw_items = doc["mission"].get("items")
    if not isinstance(raw_items, list):
        raise MissionFileError(f"{source}: mission.items is missing or not a list")
    items = []
    for i, it in enumerate(raw_items):
        where = f"{source}: mission.items[{i}]"
        if not isinstance(it, dict):
            raise MissionFileError(f"{where}: not an object")
        if it.get("type") != "SimpleItem":
            raise MissionFileError(f"{where}: type {it.get('type')!r} is not supported "
                                   "(only SimpleItem; convert complex items in QGroundControl)")
        for key in ("command", "frame", "params"):
            if key not in it:
                raise MissionFileError(f"{where}: no {key!r}")
        params = it["params"]
        if not isinstance(params, list) or len(params) != 7:
            raise MissionFileError(f"{where}: params must be a list of 7 numbers")
        p = [_number(v, f"{where}.params[{k}]") for k, v in enumerate(params)]
        auto = it.get("autoContinue", True)
        if not isinstance(auto, bool):
            raise MissionFileError(f"{where}: autoContinue must be true or false")
        items.append(Item(_int(it["frame"], f"{where}.frame"), _int(it["command"], f"{where}.command"),
                          tuple(p[:4]), p[4], p[5], p[6], auto))
    if not items:
        raise MissionFileError(f"{source}: the mission has no items")
    return items


def parse_wpl(text: str, source: str) -> list[Item]:
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines or not lines[0].strip().startswith("QGC WPL "):
        raise MissionFileError(f"{source}: not a waypoint file (the first line must be {WPL_HEADER!r})")
    items = []
    for n, line in enumerate(lines[1:], start=2):
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 12:
            raise MissionFileError(f"{source}: line {n}: {len(fields)} fields, expected 12 "
                                   "(seq current frame command p1 p2 p3 p4 x y z autocontinue)")
        try:
            seq, current, frame, command = (int(f) for f in fields[:4])
            values = [float(f) for f in fields[4:11]]
            auto = int(float(fields[11]))
        except ValueError:
            raise MissionFileError(f"{source}: line {n}: a field is not a number: {line.strip()!r}") from None
        if seq != len(items):
            raise MissionFileError(f"{source}: line {n}: seq {seq}, expected {len(items)}")
        if frame < 0 or command < 0:
            raise MissionFileError(f"{source}: line {n}: negative frame or command")
        items.append(Item(frame, command, tuple(values[:4]), values[4], values[5], values[6],
                          bool(auto), current))
    if not items:
        raise MissionFileError(f"{source}: the file has no mission items")
    return items


def read_mission(path: Path) -> list[Item]:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissionFileError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionFileError(f"{path}: cannot read: {exc}") from None
    if str(path).lower().endswith(".plan") or text.lstrip().startswith("{"):
        return parse_plan(text, str(path))
    return parse_wpl(text, str(path))


def is_home_row(item: Item, home: tuple[float, float, float]) -> bool:
    from mavkit.geo import geodetic_to_ned
    if not (item.current == 1 and item.command == NAV_WAYPOINT and item.frame == 0):
        return False
    n, e, _ = geodetic_to_ned(item.x, item.y, item.z, home)
    return math.hypot(n, e) < 1.0


def drop_home_row(items: list[Item], home, mode: str = "auto") -> tuple[list[Item], bool]:
    """(items, dropped): see the module docstring."""
    if mode == "keep" or len(items) < 2:
        return items, False
    if mode == "skip" or is_home_row(items[0], home):
        return items[1:], True
    return items, False


def _json_num(v: float):
    return v if math.isfinite(v) else None


def to_plan(items: list[Item], home) -> str:
    doc = {
        "fileType": "Plan", "groundStation": "sectorpilot", "version": 1,
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "mission": {
            "cruiseSpeed": 15, "firmwareType": 12, "hoverSpeed": 5, "vehicleType": 2, "version": 2,
            "plannedHomePosition": list(home),
            "items": [{"type": "SimpleItem", "autoContinue": it.autocontinue, "command": it.command,
                       "doJumpId": i + 1, "frame": it.frame,
                       "params": [_json_num(v) for v in (*it.params, it.x, it.y, it.z)]}
                      for i, it in enumerate(items)],
        },
    }
    return json.dumps(doc, indent=4) + "\n"


def _wpl_num(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else "nan"


def to_wpl(items: list[Item]) -> str:
    rows = [WPL_HEADER]
    for i, it in enumerate(items):
        rows.append("\t".join([str(i), "0", str(it.frame), str(it.command),
                               *(_wpl_num(v) for v in (*it.params, it.x, it.y, it.z)),
                               str(int(it.autocontinue))]))
    return "\n".join(rows) + "\n"
