"""The MAVLink parameter protocol, vehicle side, without sockets.

:class:`ParamProtocol` turns PARAM_REQUEST_LIST, PARAM_REQUEST_READ and
PARAM_SET into the PARAM_VALUE (and STATUSTEXT) messages to send back. The
values live in a :class:`~autopilot.params.ParamStore`; this module only
encodes them and validates what clients send.

Encoding follows the identity (gcs-expectations.md §2.5, §5.4, §6.5):

* ``"px4"``: INT32 parameters travel byte-wise in the float field (the C union
  ``mavlink_param_union_t``, as PX4, QGC, MAVSDK and MAVProxy decode them for a
  PX4 vehicle); REAL32 ones as floats. PARAM_SET must carry the declared type.
* ``"generic"``: every parameter is announced as REAL32 with its value cast to
  float, so that QGC (byte-wise for all types) and MAVProxy (cast for a generic
  vehicle) agree. PARAM_SET must be REAL32; an INT32 parameter needs an integral
  value.

Unknown names or indices in a read get no answer (as PX4; QGC and MAVSDK time
out and retry on their own). A refused PARAM_SET is answered at once, never by
silence: first PARAM_ERROR (development.xml; MAV_PARAM_ERROR_DOES_NOT_EXIST for
an unknown name, VALUE_OUT_OF_RANGE for a value the table refuses, TYPE_MISMATCH
for the wrong MAV_PARAM_TYPE), which MAVSDK 4.x turns into the matching
``ParamResult`` at once; then, for a known name, the old value as PARAM_VALUE,
so that QGC (which ignores PARAM_ERROR) shows the real value and MAVProxy and an
older MAVSDK see the write did not take; and a STATUSTEXT (WARNING) giving the
reason (kept under 50 characters where the reason allows, MAVLink 2 chunks
otherwise).
"""

from __future__ import annotations

import struct
from typing import Callable

from ..params import ParamDef, ParamError, ParamStore
from ..params.schema import PARAM_ID_MAX
from .dialect import mavlink as mav
from .telemetry import statustext

IDENTITIES = ("px4", "generic")
INT32, REAL32 = mav.MAV_PARAM_TYPE_INT32, mav.MAV_PARAM_TYPE_REAL32
PARAM_ERROR_TYPE_MISMATCH = 7
"""MAV_PARAM_ERROR_TYPE_MISMATCH: in MAVLink's current common.xml (MAVSDK 4.x maps it to
TypeMismatch), not yet in the pinned one, which ends at READ_ONLY (5)."""

Guard = Callable[[str, "float | int"], "str | None"]
OnChange = Callable[[str, "float | int"], None]


def int32_to_float(value: int) -> float:
    """The float whose bits are this INT32 (byte-wise encoding)."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def float_to_int32(value: float) -> int:
    """The INT32 whose bits this float carries (byte-wise decoding).

    Every INT32 round-trips except the bit patterns of signalling NaNs
    (0x7F800001..0x7FBFFFFF and their negatives), which the float conversion
    quiets; none of the table's ranges reach them."""
    return struct.unpack("<i", struct.pack("<f", value))[0]


def param_name(raw: object) -> str | None:
    """The param_id as text, or None if it is not 1..16 printable ASCII characters."""
    if isinstance(raw, (bytes, bytearray)):
        raw = bytes(raw).split(b"\0", 1)[0].decode("ascii", "replace")
    if not isinstance(raw, str):
        return None
    name = raw.split("\0", 1)[0]
    if not 0 < len(name) <= PARAM_ID_MAX or not name.isascii() or not name.isprintable():
        return None
    return name


def _type_name(param_type: object) -> str:
    return {INT32: "INT32", REAL32: "REAL32"}.get(param_type, f"type {param_type!r}")


class ParamProtocol:
    """Answers the parameter messages of one vehicle component."""

    def __init__(self, store: ParamStore, sysid: int, compid: int, identity: str = "px4", *,
                 guard: Guard | None = None, on_change: OnChange | None = None,
                 lock: Guard | None = None):
        """``guard(name, value)`` returns a reason to refuse an accepted-by-the-table value
        (called only while SEC_GAIN_GUARD is 1, and only for a change); ``lock(name, value)``
        a reason the value cannot change now (always asked, for a change: PARAM_ERROR
        PERMISSION_DENIED); ``on_change(name, value)`` is called after a new value is stored."""
        if identity not in IDENTITIES:
            raise ValueError(f"identity must be one of {IDENTITIES}, not {identity!r}")
        self.store = store
        self.sysid, self.compid = sysid, compid
        self.identity = identity
        self.guard = guard
        self.lock = lock
        self.on_change = on_change
        self._statustext_id = 0

    # -- dispatch ---------------------------------------------------------------------------
    def handle(self, msg) -> list:
        """The messages answering ``msg`` ([] for anything that is not ours). Never raises."""
        handler = {"PARAM_REQUEST_LIST": self._on_request_list,
                   "PARAM_REQUEST_READ": self._on_request_read,
                   "PARAM_SET": self._on_set}.get(msg.get_type())
        if handler is None or not self._for_us(msg):
            return []
        try:
            return handler(msg)
        except (ValueError, TypeError, OverflowError, struct.error):    # malformed content
            return []

    def _for_us(self, msg) -> bool:
        return (getattr(msg, "target_system", 0) in (0, self.sysid)
                and getattr(msg, "target_component", 0) in (0, self.compid))

    # -- encoding ---------------------------------------------------------------------------
    def wire_type(self, definition: ParamDef) -> int:
        """The MAV_PARAM_TYPE announced for this parameter under our identity."""
        return INT32 if definition.type is int and self.identity == "px4" else REAL32

    def encode(self, definition: ParamDef, value: float | int) -> float:
        """The param_value field for this value."""
        if self.wire_type(definition) == INT32:
            return int32_to_float(int(value))
        return float(value)

    def decode(self, definition: ParamDef, param_value: object, param_type: object) -> float | int:
        """The number a PARAM_SET carries, or ParamError if its type is not the announced one."""
        expected = self.wire_type(definition)
        if param_type != expected:
            raise ParamError(f"{definition.name}: {_type_name(param_type)} sent, "
                             f"{_type_name(expected)} expected")
        if isinstance(param_value, bool) or not isinstance(param_value, (int, float)):
            raise ParamError(f"{definition.name}: value {param_value!r} is not a number")
        if expected == INT32:
            return float_to_int32(float(param_value))
        return float(param_value)

    def param_value(self, name: str) -> object:
        """PARAM_VALUE for the current value of ``name``."""
        definition = self.store.definition(name)
        return mav.MAVLink_param_value_message(
            name.encode("ascii"), self.encode(definition, self.store.get(name)),
            self.wire_type(definition), len(self.store), self.store.index(name))

    # -- messages ---------------------------------------------------------------------------
    def _on_request_list(self, msg) -> list:
        return [self.param_value(d.name) for d in self.store.definitions]

    def _on_request_read(self, msg) -> list:
        index = msg.param_index
        if index == -1:
            name = param_name(msg.param_id)
            return [self.param_value(name)] if name is not None and name in self.store else []
        if isinstance(index, int) and 0 <= index < len(self.store):
            return [self.param_value(self.store.definitions[index].name)]
        return []

    def _on_set(self, msg) -> list:
        name = param_name(msg.param_id)
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        if name is None or name not in self.store:
            shown = name if name is not None else ascii(msg.param_id)[:24]
            error = [self._param_error(source, name, -1, mav.MAV_PARAM_ERROR_DOES_NOT_EXIST)] if name else []
            return error + self._warning(f"unknown parameter {shown}")
        definition = self.store.definition(name)
        try:
            decoded = self.decode(definition, msg.param_value, msg.param_type)
        except ParamError as refused:
            return self._refused(source, name, PARAM_ERROR_TYPE_MISMATCH, str(refused))
        try:
            value = definition.check(decoded)
        except ParamError as refused:
            return self._refused(source, name, mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, str(refused))
        if value != self.store.get(name):
            locked = self.lock(name, value) if self.lock is not None else None
            if locked:
                return self._refused(source, name, mav.MAV_PARAM_ERROR_PERMISSION_DENIED,
                                     f"{name} refused: {locked}")
            reason = self._guard_reason(name, value)
            if reason:
                return self._refused(source, name, mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE,
                                     f"{name} refused: {reason}")
            self.store.set(name, value)
            if self.on_change is not None:
                self.on_change(name, value)
        return [self.param_value(n) for n in self.store.names_of(name)]     # and its aliases

    def _refused(self, source: tuple[int, int], name: str, error: int, reason: str) -> list:
        """PARAM_ERROR, the unchanged value, and the reason as a STATUSTEXT."""
        return ([self._param_error(source, name, self.store.index(name), error), self.param_value(name)]
                + self._warning(reason))

    @staticmethod
    def _param_error(source: tuple[int, int], name: str, index: int, error: int) -> object:
        return mav.MAVLink_param_error_message(source[0], source[1], name.encode("ascii"), index, error)

    def _guard_reason(self, name: str, value: float | int) -> str | None:
        if self.guard is None or not self.store.by_target("gain_guard"):
            return None
        return self.guard(name, value)

    def _warning(self, text: str) -> list:
        self._statustext_id = self._statustext_id % 65535 + 1
        return statustext(mav.MAV_SEVERITY_WARNING, text, self._statustext_id)
