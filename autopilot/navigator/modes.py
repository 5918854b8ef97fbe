"""The flight modes we fly, and their numbers on the wire.

Two encodings are data here, so that the MAVLink side only looks them up:

* PX4's packed ``custom_mode`` (``main_mode << 16 | sub_mode << 24``, bits 0-15
  zero), which MAVSDK, QGroundControl and MAVProxy decode for a PX4 identity
  (mavsdk-contract 7.1, gcs-expectations 2.1);
* the MAVLink standard modes (``MAV_STANDARD_MODE``, common.xml) for
  AVAILABLE_MODES, CURRENT_MODE and MAV_CMD_DO_SET_STANDARD_MODE. OFFBOARD has
  no standard mode and is listed with ``MAV_STANDARD_MODE_NON_STANDARD``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

# PX4 main modes (px4_custom_mode.h)
PX4_MAIN_MANUAL, PX4_MAIN_ALTCTL, PX4_MAIN_POSCTL, PX4_MAIN_AUTO = 1, 2, 3, 4
PX4_MAIN_OFFBOARD, PX4_MAIN_STABILIZED = 6, 7
# PX4 AUTO sub modes
PX4_SUB_TAKEOFF, PX4_SUB_LOITER, PX4_SUB_MISSION, PX4_SUB_RTL, PX4_SUB_LAND = 2, 3, 4, 5, 6

# MAV_STANDARD_MODE values (common.xml)
STANDARD_NON_STANDARD, STANDARD_POSITION_HOLD, STANDARD_ORBIT, STANDARD_CRUISE = 0, 1, 2, 3
STANDARD_ALTITUDE_HOLD, STANDARD_SAFE_RECOVERY, STANDARD_MISSION = 4, 5, 6
STANDARD_LAND, STANDARD_TAKEOFF = 7, 8

# MAV_MODE_PROPERTY bits (development.xml), for AVAILABLE_MODES.properties
PROPERTY_ADVANCED, PROPERTY_NOT_USER_SELECTABLE = 1, 2


class FlightMode(enum.Enum):
    """The modes the navigator implements (DESCEND and TERMINATION only as failsafes)."""

    POSITION = "Position"
    ALTITUDE = "Altitude"
    STABILIZED = "Stabilized"
    HOLD = "Hold"
    TAKEOFF = "Takeoff"
    LAND = "Land"
    RETURN = "Return"
    MISSION = "Mission"
    OFFBOARD = "Offboard"
    DESCEND = "Descend"             # PX4's NAVIGATION_STATE_DESCEND: land without a position
    TERMINATION = "Termination"     # PX4's NAVIGATION_STATE_TERMINATION: motors off

    __hash__ = object.__hash__      # members are singletons; Enum's hash (of the name, in
    # Python) costs ~0.5 µs, and the commander looks modes up every control step


@dataclass(frozen=True, slots=True)
class ModeInfo:
    """One mode as AVAILABLE_MODES lists it."""

    mode: FlightMode
    px4_main: int
    px4_sub: int
    standard_mode: int          # MAV_STANDARD_MODE; 0 = NON_STANDARD (custom only)
    properties: int = 0         # MAV_MODE_PROPERTY bits

    @property
    def name(self) -> str:
        """The human name (AVAILABLE_MODES.mode_name, STATUSTEXT)."""
        return self.mode.value

    @property
    def custom_mode(self) -> int:
        return px4_pack(self.px4_main, self.px4_sub)

    @property
    def is_standard(self) -> bool:
        return self.standard_mode != STANDARD_NON_STANDARD


MODES: tuple[ModeInfo, ...] = (
    ModeInfo(FlightMode.POSITION, PX4_MAIN_POSCTL, 0, STANDARD_POSITION_HOLD),
    ModeInfo(FlightMode.ALTITUDE, PX4_MAIN_ALTCTL, 0, STANDARD_ALTITUDE_HOLD),
    ModeInfo(FlightMode.STABILIZED, PX4_MAIN_STABILIZED, 0, STANDARD_NON_STANDARD),
    ModeInfo(FlightMode.HOLD, PX4_MAIN_AUTO, PX4_SUB_LOITER, STANDARD_NON_STANDARD),
    ModeInfo(FlightMode.MISSION, PX4_MAIN_AUTO, PX4_SUB_MISSION, STANDARD_MISSION),
    ModeInfo(FlightMode.RETURN, PX4_MAIN_AUTO, PX4_SUB_RTL, STANDARD_SAFE_RECOVERY),
    ModeInfo(FlightMode.LAND, PX4_MAIN_AUTO, PX4_SUB_LAND, STANDARD_LAND, PROPERTY_NOT_USER_SELECTABLE),
    ModeInfo(FlightMode.TAKEOFF, PX4_MAIN_AUTO, PX4_SUB_TAKEOFF, STANDARD_TAKEOFF,
             PROPERTY_NOT_USER_SELECTABLE),
    ModeInfo(FlightMode.OFFBOARD, PX4_MAIN_OFFBOARD, 0, STANDARD_NON_STANDARD),
)
"""Every mode, in AVAILABLE_MODES order (index i is ``mode_index`` i + 1).

HOLD is custom-only: MAV_STANDARD_MODE has no "hold/loiter" entry
(POSITION_HOLD is the *manual* position mode), as in PX4, which lists Hold as
non-standard. Position, Altitude and Stabilized are PX4's manual modes (sticks:
MANUAL_CONTROL); MAV_STANDARD_MODE has POSITION_HOLD and ALTITUDE_HOLD for the
first two and nothing for Stabilized. Takeoff and Land are not user-selectable
(gcs-expectations 2.2).
"""

FAILSAFE_MODES: tuple[ModeInfo, ...] = (
    ModeInfo(FlightMode.DESCEND, PX4_MAIN_AUTO, PX4_SUB_LAND, STANDARD_NON_STANDARD,
             PROPERTY_NOT_USER_SELECTABLE),
    ModeInfo(FlightMode.TERMINATION, PX4_MAIN_MANUAL, 0, STANDARD_NON_STANDARD,
             PROPERTY_NOT_USER_SELECTABLE),
)
"""Modes only a failsafe enters, reported as PX4 reports them (get_px4_custom_mode): Descend
as AUTO/LAND, Termination as MANUAL. Not in AVAILABLE_MODES (their custom modes belong to
Land and Manual) and not selectable."""

MANUAL_MODES = frozenset({FlightMode.POSITION, FlightMode.ALTITUDE, FlightMode.STABILIZED})
"""The modes flown with sticks: entering one needs a recent MANUAL_CONTROL."""

_BY_MODE = {info.mode: info for info in MODES + FAILSAFE_MODES}
_BY_PX4 = {(info.px4_main, info.px4_sub): info.mode for info in MODES}
_BY_STANDARD = {info.standard_mode: info.mode for info in MODES if info.is_standard}


def px4_pack(main_mode: int, sub_mode: int) -> int:
    """``main_mode << 16 | sub_mode << 24``."""
    return (main_mode & 0xFF) << 16 | (sub_mode & 0xFF) << 24


def px4_unpack(custom_mode: int) -> tuple[int, int]:
    """custom_mode -> (main_mode, sub_mode)."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def mode_info(mode: FlightMode) -> ModeInfo:
    return _BY_MODE[mode]


def px4_custom_mode(mode: FlightMode) -> int:
    """The HEARTBEAT custom_mode of ``mode`` (PX4 layout)."""
    return _BY_MODE[mode].custom_mode


def mode_from_px4(main_mode: int, sub_mode: int) -> FlightMode | None:
    """The mode DO_SET_MODE (param2, param3) or SET_MODE asks for; None if we do not fly it.

    Non-AUTO main modes ignore the sub mode, as PX4 does (MAVSDK sends 0, others may not).
    """
    if main_mode != PX4_MAIN_AUTO:
        sub_mode = 0
    return _BY_PX4.get((int(main_mode), int(sub_mode)))


def mode_from_custom_mode(custom_mode: int) -> FlightMode | None:
    """The mode a packed custom_mode (SET_MODE, AVAILABLE_MODES) names; None if unknown."""
    return mode_from_px4(*px4_unpack(int(custom_mode)))


def standard_mode(mode: FlightMode) -> int:
    """MAV_STANDARD_MODE of ``mode`` (0 = NON_STANDARD) for CURRENT_MODE."""
    return _BY_MODE[mode].standard_mode


PX4_MODE_NAMES = {
    (1, 0): "Manual", (2, 0): "Altitude", (3, 0): "Position", (5, 0): "Acro", (6, 0): "Offboard",
    (7, 0): "Stabilized", (8, 0): "Rattitude",
    (4, 1): "Ready", (4, 2): "Takeoff", (4, 3): "Hold", (4, 4): "Mission", (4, 5): "Return",
    (4, 6): "Land", (4, 8): "Follow Me", (4, 9): "Precision Land",
}
"""PX4's mode names as QGroundControl shows them, by (main mode, sub mode); the modes this
vehicle flies use the same names (``FlightMode`` values)."""


def mode_name(custom_mode: int) -> str:
    """The PX4 name of a packed custom_mode (QGroundControl's), or its hex value if unknown."""
    main, sub = px4_unpack(int(custom_mode))
    name = PX4_MODE_NAMES.get((main, sub if main == PX4_MAIN_AUTO else 0))
    return name if name is not None else f"custom 0x{int(custom_mode):08x}"


def mode_from_standard(standard: int) -> FlightMode | None:
    """The mode DO_SET_STANDARD_MODE asks for; None for modes we do not have (ORBIT, CRUISE, ...)."""
    return _BY_STANDARD.get(int(standard))
