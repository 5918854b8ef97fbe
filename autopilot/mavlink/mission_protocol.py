"""The MAVLink mission protocol, vehicle side, without sockets.

:class:`MissionProtocol` answers the mission micro-service for the three mission
types, mission (0), fence (1) and rally (2), each with its own stored list
(:class:`MissionStore`), and is driven by the wall clock: ``handle(msg, now_s)``
for each message and ``poll(now_s)`` for re-requests and time-outs; both return
the messages to send. Every type is transferred the same way (QGroundControl's
fence editor, MAVSDK's Geofence plugin and MissionRaw with mission_type rally
all send MISSION_COUNT with the mission_type, as PX4 expects); what differs is
the validation of the items: missions item by item
(:func:`~autopilot.navigator.mission_items.validate`), fences as a list
(:func:`~autopilot.geofence.fence_error`: vertex counts, radii, groups) and
rally points (:func:`~autopilot.navigator.rally.rally_error`), refused with
PX4's MISSION_ACK result where PX4 checks and the specific INVALID_PARAMn where
it does not, and a STATUSTEXT saying why for fence and rally.

Upload (GCS -> vehicle): MISSION_COUNT, then MISSION_REQUEST_INT for seq
0..n-1 (always the _INT form: MAVSDK refuses a plain MISSION_REQUEST from a
non-ArduPilot vehicle), MISSION_ITEM_INT or the legacy MISSION_ITEM in reply,
each checked as it arrives, and a MISSION_ACK to the sender (all with the
upload's mission_type). The stored list changes only when the upload is
complete (``on_items``), so an aborted upload leaves the old one in place.
One upload at a time: a new MISSION_COUNT of any type restarts it.
A wrong seq is re-requested; after ``retries`` wrong items in a row the
upload ends with MAV_MISSION_INVALID_SEQUENCE. Silence is re-requested every
``timeout_s``; after ``retries`` re-requests the upload ends with
MAV_MISSION_OPERATION_CANCELLED (0.5 s x 5: MAVSDK's own budget, about 3 s).

Download: MISSION_REQUEST_LIST -> MISSION_COUNT; each MISSION_REQUEST_INT or
MISSION_REQUEST -> MISSION_ITEM_INT (QGC, MAVSDK and MAVProxy all take the _INT
form; it keeps full precision). Requests are answered from ``get_items()``
without a session, so retransmitted or repeated requests need no state. The
GCS's final MISSION_ACK needs no answer.

Decisions where the references are silent:

* A mission type without a store (the protocol built without ``fence`` or
  ``rally``): downloads get MISSION_COUNT 0 (no popup in QGC); an upload of 0
  items is ACCEPTED (true: nothing is stored), an upload of items is refused
  with MAV_MISSION_UNSUPPORTED at once, because accepting a geofence the
  vehicle does not enforce would be a lie with safety consequences.
* MISSION_CLEAR_ALL with MAV_MISSION_TYPE_ALL clears all three, as PX4.
* Seq 0 is the first mission item, as in PX4, QGC and MAVSDK. MAVProxy's
  ``wp load`` sends line 0 of a QGC WPL file (ArduPilot's home row) as seq 0:
  it is stored and flown as item 0, like PX4 does; no heuristic can tell it
  from MAVSDK's first waypoint (also NAV_WAYPOINT with current=1). Files meant
  for this vehicle should start with a real first item.
* A retransmitted last item after our final ACK (the ACK was lost) is
  answered with the ACK again.
* ``on_items`` may return a reason to refuse a complete list (a fence that
  does not contain home); the upload then ends with MAV_MISSION_DENIED and a
  STATUSTEXT (WARNING).
* MISSION_SET_CURRENT out of range or refused by ``set_current``: a STATUSTEXT
  (WARNING) and no MISSION_CURRENT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple, Sequence

from ..geofence import MAX_FENCE_ITEMS, fence_error
from ..navigator.mission_items import (FRAME_LOCAL_NED, GLOBAL_FRAMES, MAX_ITEMS, MISSION_ACCEPTED,
                                       MISSION_DENIED, MISSION_INVALID_PARAM5_X,
                                       MISSION_INVALID_PARAM6_Y, MISSION_INVALID_SEQUENCE,
                                       MISSION_NO_SPACE, MISSION_UNSUPPORTED, MissionItem, Refusal,
                                       mission_refusal, validate)
from ..navigator.rally import MAX_RALLY_ITEMS, rally_error
from .dialect import mavlink as mav
from .telemetry import statustext

MISSION, FENCE, RALLY, ALL = 0, 1, 2, 255
OPERATION_CANCELLED = mav.MAV_MISSION_OPERATION_CANCELLED
INT32_MIN, INT32_MAX = -2**31, 2**31 - 1
LOCAL_SCALE = 1e4           # MISSION_ITEM_INT local frames: x, y in m * 1e4

OnMission = Callable[[list[MissionItem]], "str | None"]
GetItems = Callable[[], list[MissionItem]]
SetCurrent = Callable[[int], "str | None"]
Check = Callable[[Sequence[MissionItem], bool], "Refusal | None"]


class MissionStore(NamedTuple):
    """One mission type's list: ``on_items(items)`` takes a complete validated upload ([] on
    clear) and may return why it refuses it; ``get_items()`` gives the stored list."""

    on_items: OnMission
    get_items: GetItems


# -- items on the wire -----------------------------------------------------------------------
def item_from_int(msg) -> MissionItem:
    """A MISSION_ITEM_INT as stored (local frames in metres, global in degE7)."""
    x, y = msg.x, msg.y
    if msg.frame == FRAME_LOCAL_NED:
        x, y = x / LOCAL_SCALE, y / LOCAL_SCALE
    return MissionItem(msg.seq, msg.frame, msg.command, msg.param1, msg.param2, msg.param3,
                       msg.param4, x, y, msg.z, bool(msg.autocontinue))


def item_from_legacy(msg) -> MissionItem:
    """A MISSION_ITEM (float degrees) as stored; non-finite coordinates are kept for
    validation to refuse, except in non-position frames where x, y are plain params."""
    x, y = msg.x, msg.y
    if msg.frame in GLOBAL_FRAMES:
        x, y = (round(v * 1e7) if math.isfinite(v) else v for v in (x, y))
    elif msg.frame != FRAME_LOCAL_NED:
        x, y = (round(v) if math.isfinite(v) else 0 for v in (x, y))
    return MissionItem(msg.seq, msg.frame, msg.command, msg.param1, msg.param2, msg.param3,
                       msg.param4, x, y, msg.z, bool(msg.autocontinue))


def _wire_int(value: int | float, scale: float) -> int | None:
    """A stored coordinate as a MISSION_ITEM_INT field, or None if it does not fit an int32."""
    if not math.isfinite(float(value)):
        return None
    wire = round(value * scale)
    return wire if INT32_MIN <= wire <= INT32_MAX else None


def _wire_xy(item: MissionItem) -> tuple[int | None, int | None]:
    scale = LOCAL_SCALE if item.frame == FRAME_LOCAL_NED else 1
    return _wire_int(item.x, scale), _wire_int(item.y, scale)


def item_error(item: MissionItem) -> int | None:
    """The MAV_MISSION_RESULT refusing an uploaded item, or None: :func:`validate`, and
    coordinates that MISSION_ITEM_INT can carry back in a download."""
    error = validate(item)
    if error is not None:
        return error
    x, y = _wire_xy(item)
    if x is None:
        return MISSION_INVALID_PARAM5_X
    return MISSION_INVALID_PARAM6_Y if y is None else None


def item_to_int(item: MissionItem, seq: int, target: tuple[int, int],
                mission_type: int = MISSION) -> object:
    """MISSION_ITEM_INT for a stored item (current 0)."""
    x, y = _wire_xy(item)
    return mav.MAVLink_mission_item_int_message(
        target[0], target[1], seq, item.frame, item.command, 0, int(item.autocontinue),
        item.param1, item.param2, item.param3, item.param4, x or 0, y or 0, item.z, mission_type)


def _mission_check(items: Sequence[MissionItem], complete: bool) -> Refusal | None:
    """Each item as it arrives; complete, the DO_JUMP targets (:func:`mission_refusal`)."""
    if complete:
        return mission_refusal(items)
    if not items:
        return None
    error = item_error(items[-1])
    return None if error is None else Refusal(error, "")


@dataclass(frozen=True)
class _Kind:
    """One mission type as the protocol serves it."""

    mission_type: int
    name: str                       # in STATUSTEXTs
    store: MissionStore | None      # None: not supported (empty, uploads of items refused)
    max_items: int
    check: Check                    # (items so far, complete) -> why they are refused


@dataclass
class _Upload:
    """One upload in progress."""
    partner: tuple[int, int]
    kind: _Kind
    count: int
    last_send_s: float
    items: list[MissionItem] = field(default_factory=list)
    timeouts: int = 0           # re-requests after silence since the last good item
    wrong: int = 0              # wrong-seq items in a row

    @property
    def expected(self) -> int:
        return len(self.items)


class MissionProtocol:
    """The mission micro-service of one vehicle component: missions, fence and rally points."""

    def __init__(self, sysid: int, compid: int, on_mission: OnMission, get_items: GetItems,
                 set_current: SetCurrent, *, mission_state: Callable[[], int] | None = None,
                 current: Callable[[], int] | None = None,
                 fence: MissionStore | None = None, rally: MissionStore | None = None,
                 timeout_s: float = 0.5, retries: int = 5):
        """``on_mission(items)``: a complete validated upload, or [] on clear; may return a
        refusal reason. ``get_items()``: the stored mission. ``set_current(seq)``: make seq
        current, or return why not. ``mission_state()``: MISSION_STATE for MISSION_CURRENT
        (0, unknown, without it). ``current()``: the current item after a set-current (a
        DO_JUMP set current in flight is followed at once; without it, the seq set).
        ``fence``, ``rally``: the stores of those types (None: answered as empty)."""
        self.sysid, self.compid = sysid, compid
        self.get_items, self.set_current = get_items, set_current
        self.mission_state = mission_state or (lambda: 0)
        self.current = current
        self.timeout_s, self.retries = timeout_s, retries
        self._kinds = {
            MISSION: _Kind(MISSION, "Mission", MissionStore(on_mission, get_items), MAX_ITEMS,
                           _mission_check),
            FENCE: _Kind(FENCE, "Geofence", fence, MAX_FENCE_ITEMS, fence_error),
            RALLY: _Kind(RALLY, "Rally points", rally, MAX_RALLY_ITEMS, rally_error),
        }
        self._upload: _Upload | None = None
        self._finished: tuple[tuple[int, int], int, int] | None = None  # (partner, count, type) ACKed
        self._statustext_id = 0

    @property
    def uploading(self) -> bool:
        return self._upload is not None

    # -- dispatch ---------------------------------------------------------------------------
    def handle(self, msg, now_s: float) -> list:
        """The messages answering ``msg`` ([] for anything that is not ours). Never raises."""
        handler = getattr(self, f"_on_{msg.get_type()}", None)
        if handler is None or not self._for_us(msg):
            return []
        try:
            return handler(msg, (msg.get_srcSystem(), msg.get_srcComponent()), now_s)
        except (ValueError, TypeError, OverflowError):      # malformed content: ignore it
            return []

    def poll(self, now_s: float) -> list:
        """Re-request the expected item after ``timeout_s`` of silence; give up after
        ``retries`` re-requests."""
        up = self._upload
        if up is None or now_s - up.last_send_s < self.timeout_s:
            return []
        if up.timeouts >= self.retries:
            self._upload = None
            return [self._ack(up.partner, OPERATION_CANCELLED, up.kind.mission_type)]
        up.timeouts += 1
        return self._request(up, now_s)

    def _for_us(self, msg) -> bool:
        return (getattr(msg, "target_system", 0) in (0, self.sysid)
                and getattr(msg, "target_component", 0) in (0, self.compid))

    # -- replies ----------------------------------------------------------------------------
    def _ack(self, target: tuple[int, int], result: int, mission_type: int = MISSION) -> object:
        return mav.MAVLink_mission_ack_message(target[0], target[1], result, mission_type)

    def _request(self, up: _Upload, now_s: float) -> list:
        up.last_send_s = now_s
        return [mav.MAVLink_mission_request_int_message(up.partner[0], up.partner[1], up.expected,
                                                        up.kind.mission_type)]

    def _warning(self, text: str) -> list:
        self._statustext_id = self._statustext_id % 65535 + 1
        return statustext(mav.MAV_SEVERITY_WARNING, text, self._statustext_id)

    # -- upload -----------------------------------------------------------------------------
    def _on_MISSION_COUNT(self, msg, source, now_s) -> list:
        kind, count = self._kinds.get(msg.mission_type), msg.count
        if kind is None:
            return [self._ack(source, MISSION_UNSUPPORTED, msg.mission_type)]
        if kind.store is None:
            return [self._ack(source, MISSION_ACCEPTED if count == 0 else MISSION_UNSUPPORTED,
                              kind.mission_type)]
        self._upload = self._finished = None    # a new count restarts any upload
        if count > kind.max_items:
            return [self._ack(source, MISSION_NO_SPACE, kind.mission_type)]
        if count == 0:
            return self._complete(source, [], kind)
        self._upload = _Upload(source, kind, count, now_s)
        return self._request(self._upload, now_s)

    def _on_MISSION_ITEM_INT(self, msg, source, now_s) -> list:
        return self._on_item(msg, item_from_int, source, now_s)

    def _on_MISSION_ITEM(self, msg, source, now_s) -> list:
        return self._on_item(msg, item_from_legacy, source, now_s)

    def _on_item(self, msg, convert, source, now_s) -> list:
        up, kind = self._upload, msg.mission_type
        if up is None or up.partner != source:
            if self._finished == (source, msg.seq + 1, kind):     # our final ACK was lost
                return [self._ack(source, MISSION_ACCEPTED, kind)]
            return []
        if kind != up.kind.mission_type:
            return []
        if msg.seq != up.expected:
            up.wrong += 1
            if up.wrong > self.retries:
                self._upload = None
                return [self._ack(source, MISSION_INVALID_SEQUENCE, kind)]
            return self._request(up, now_s)
        up.items.append(convert(msg))
        refused = up.kind.check(up.items, False)
        if refused is None and up.expected == up.count:
            refused = up.kind.check(up.items, True)
        if refused is not None:
            self._upload = None
            return self._refuse(source, up.kind, refused.result, refused.reason)
        up.wrong = up.timeouts = 0
        if up.expected < up.count:
            return self._request(up, now_s)
        self._upload = None
        return self._complete(source, up.items, up.kind)

    def _refuse(self, source, kind: _Kind, result: int, reason: str) -> list:
        """The MISSION_ACK ending an upload with ``result``, and a STATUSTEXT if there is a reason."""
        ack = self._ack(source, result, kind.mission_type)
        return [ack, *self._warning(f"{kind.name} refused: {reason}")] if reason else [ack]

    def _complete(self, source, items: list[MissionItem], kind: _Kind) -> list:
        """Hand a complete list (or [] to clear) over and ACK it; DENIED if the store refuses."""
        refused = kind.store.on_items(list(items))
        if refused:
            return self._refuse(source, kind, MISSION_DENIED, refused)
        self._finished = (source, len(items), kind.mission_type)
        return [self._ack(source, MISSION_ACCEPTED, kind.mission_type)]

    def _on_MISSION_ACK(self, msg, source, now_s) -> list:
        """From the GCS: the end of a download, or the cancellation of its upload."""
        if self._upload is not None and self._upload.partner == source:
            self._upload = None
        return []

    # -- download, clear, current -------------------------------------------------------------
    def _stored(self, mission_type: int) -> list[MissionItem] | None:
        """The stored list of a type ([] if it has no store), None for an unknown type."""
        kind = self._kinds.get(mission_type)
        if kind is None:
            return None
        return kind.store.get_items() if kind.store is not None else []

    def _on_MISSION_REQUEST_LIST(self, msg, source, now_s) -> list:
        items = self._stored(msg.mission_type)
        if items is None:
            return [self._ack(source, MISSION_UNSUPPORTED, msg.mission_type)]
        return [mav.MAVLink_mission_count_message(source[0], source[1], len(items), msg.mission_type)]

    def _on_MISSION_REQUEST_INT(self, msg, source, now_s) -> list:
        items = self._stored(msg.mission_type) or []
        if not 0 <= msg.seq < len(items):
            return [self._ack(source, MISSION_INVALID_SEQUENCE, msg.mission_type)]
        return [item_to_int(items[msg.seq], msg.seq, source, msg.mission_type)]

    _on_MISSION_REQUEST = _on_MISSION_REQUEST_INT

    def _on_MISSION_CLEAR_ALL(self, msg, source, now_s) -> list:
        kind = msg.mission_type
        if kind == ALL:
            self._upload = None
            replies = [r for k in self._kinds.values() if k.store is not None
                       for r in self._complete(source, [], k)]
            refused = [r for r in replies if r.get_type() != "MISSION_ACK" or r.type != MISSION_ACCEPTED]
            return refused or [self._ack(source, MISSION_ACCEPTED, ALL)]
        if kind not in self._kinds:
            return [self._ack(source, MISSION_UNSUPPORTED, kind)]
        if self._kinds[kind].store is None:
            return [self._ack(source, MISSION_ACCEPTED, kind)]     # nothing stored
        self._upload = None
        return self._complete(source, [], self._kinds[kind])

    def _on_MISSION_SET_CURRENT(self, msg, source, now_s) -> list:
        items = self.get_items()
        if not 0 <= msg.seq < len(items):
            return self._warning(f"Mission item {msg.seq} does not exist ({len(items)} items)")
        refused = self.set_current(msg.seq)
        if refused:
            return self._warning(f"Mission item {msg.seq}: {refused}")
        seq = msg.seq if self.current is None else self.current()
        return [mav.MAVLink_mission_current_message(seq, len(items), self.mission_state(), 0)]
