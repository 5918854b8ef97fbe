"""Failsafe actions, their options, and what each PX4 parameter value asks for.

Ported from PX4's ``commander/failsafe`` (framework.h, failsafe.cpp): the same actions in
the same order of precedence (a later one wins), the same clear conditions and user-takeover
rules, and the same mapping from NAV_DLL_ACT, NAV_RCL_ACT, GF_ACTION, COM_LOW_BAT_ACT and
COM_OBL_RC_ACT values to actions. SEC_FS_ACT (the sector-stability failsafe) is this
project's and follows the same pattern.
"""

from __future__ import annotations

import enum

from ..navigator.modes import FlightMode


class Action(enum.IntEnum):
    """PX4's FailsafeBase::Action; a larger value takes precedence."""

    NONE = 0
    WARN = 1
    FALLBACK_POSCTRL = 2
    FALLBACK_ALTCTRL = 3
    FALLBACK_STAB = 4
    HOLD = 5
    RTL = 6
    LAND = 7
    DESCEND = 8
    DISARM = 9
    TERMINATE = 10

    @property
    def text(self) -> str:
        """PX4's description (events enum failsafe_action_t), as QGroundControl shows it."""
        return _ACTION_TEXT[self]


_ACTION_TEXT = {
    Action.NONE: "none", Action.WARN: "warning", Action.FALLBACK_POSCTRL: "fallback to position control",
    Action.FALLBACK_ALTCTRL: "fallback to altitude control", Action.FALLBACK_STAB: "fallback to stabilized",
    Action.HOLD: "hold", Action.RTL: "RTL", Action.LAND: "land", Action.DESCEND: "descend",
    Action.DISARM: "disarm", Action.TERMINATE: "terminate",
}


class Clear(enum.IntEnum):
    """PX4's ClearCondition: when an action whose condition cleared is removed."""

    WHEN_CONDITION_CLEARS = 0
    ON_MODE_CHANGE_OR_DISARM = 1
    ON_DISARM = 2
    NEVER = 3


class Takeover(enum.IntEnum):
    """PX4's UserTakeoverAllowed; a larger value is more restrictive."""

    ALWAYS = 0
    ALWAYS_MODE_SWITCH_ONLY = 1
    AUTO = 2            # COM_FAIL_ACT_T > 0: Hold first, takeover by mode switch; else mode switch
    NEVER = 3


class Cause(enum.IntEnum):
    """Why a failsafe is active: PX4's causes (0-6) and this vehicle's own (7 on).

    The values are those of the dialect's FAILSAFE_CAUSE enum (FAILSAFE_STATUS.cause).
    """

    GENERIC = 0
    MANUAL_CONTROL_LOSS = 1
    GCS_CONNECTION_LOSS = 2
    BATTERY_LOW = 3
    BATTERY_CRITICAL = 4
    BATTERY_EMERGENCY = 5
    REMAINING_FLIGHT_TIME_LOW = 6
    OFFBOARD_LOSS = 7
    GEOFENCE_BREACH = 8
    POSITION_LOSS = 9
    BATTERY_UNHEALTHY = 10
    SECTOR_STABILITY = 11

    @property
    def text(self) -> str:
        return _CAUSE_TEXT[self]


_CAUSE_TEXT = {
    Cause.GENERIC: "", Cause.MANUAL_CONTROL_LOSS: "manual control loss",
    Cause.GCS_CONNECTION_LOSS: "GCS connection loss", Cause.BATTERY_LOW: "low battery level",
    Cause.BATTERY_CRITICAL: "critical battery level", Cause.BATTERY_EMERGENCY: "emergency battery level",
    Cause.REMAINING_FLIGHT_TIME_LOW: "remaining flight time low", Cause.OFFBOARD_LOSS: "offboard loss",
    Cause.GEOFENCE_BREACH: "geofence breach", Cause.POSITION_LOSS: "position loss",
    Cause.BATTERY_UNHEALTHY: "battery unhealthy", Cause.SECTOR_STABILITY: "sector stability violated",
}


class Options:
    """PX4's ActionOptions: one condition's action and how it may end. Templates are built
    once per configuration; the framework copies one when a condition starts failing."""

    __slots__ = ("action", "clear", "cause", "takeover", "state_failure", "activated", "id")

    def __init__(self, action: Action = Action.NONE, clear: Clear = Clear.WHEN_CONDITION_CLEARS,
                 cause: Cause = Cause.GENERIC, takeover: Takeover = Takeover.AUTO):
        self.action, self.clear, self.cause, self.takeover = action, clear, cause, takeover
        self.state_failure = False      # the condition fails now (an action may outlive it)
        self.activated = False          # checked in the current update
        self.id = -1

    def copy(self, caller_id: int) -> "Options":
        o = Options(self.action, self.clear, self.cause, self.takeover)
        o.id = caller_id
        return o

    def __repr__(self) -> str:
        return (f"Options({self.action.name}, {self.clear.name}, {self.cause.name}, "
                f"{self.takeover.name}, failing={self.state_failure})")


# -- parameter values -> actions (failsafe.cpp) ---------------------------------------------

# NAV_DLL_ACT / NAV_RCL_ACT values (gcs_connection_loss_failsafe_mode)
LINK_DISABLED, LINK_HOLD, LINK_RETURN, LINK_LAND, LINK_TERMINATE, LINK_DISARM = 0, 1, 2, 3, 5, 6
LINK_HOLD_NO_FAILSAFE = 7
# GF_ACTION values (geofence_violation_action)
GF_NONE, GF_WARNING, GF_HOLD, GF_RETURN, GF_TERMINATE, GF_LAND = 0, 1, 2, 3, 4, 5
# COM_LOW_BAT_ACT values (LowBatteryAction)
BAT_WARNING, BAT_RETURN, BAT_LAND, BAT_RETURN_OR_LAND = 0, 1, 2, 3
# COM_OBL_RC_ACT values (offboard_loss_failsafe_mode)
OBL_POSITION, OBL_ALTITUDE, OBL_STABILIZED, OBL_RETURN, OBL_LAND, OBL_HOLD, OBL_TERMINATE, \
    OBL_DISARM = range(8)
# SEC_FS_ACT values (this project's)
SEC_OFF, SEC_WARNING, SEC_HOLD, SEC_LAND = 0, 1, 2, 3
# battery warning levels (battery_status_s::WARNING_*)
WARNING_NONE, WARNING_LOW, WARNING_CRITICAL, WARNING_EMERGENCY, WARNING_FAILED = 0, 1, 2, 3, 4


def from_link_loss_act(value: int, cause: Cause) -> Options:
    """Failsafe::fromNavDllOrRclActParam (NAV_DLL_ACT, NAV_RCL_ACT)."""
    mode_change = Clear.ON_MODE_CHANGE_OR_DISARM
    if value == LINK_HOLD:
        return Options(Action.HOLD, mode_change, cause)
    if value == LINK_RETURN:
        return Options(Action.RTL, mode_change, cause)
    if value == LINK_LAND:
        return Options(Action.LAND, mode_change, cause)
    if value == LINK_TERMINATE:
        return Options(Action.TERMINATE, Clear.NEVER, cause, Takeover.NEVER)
    if value == LINK_DISARM:
        return Options(Action.DISARM, Clear.WHEN_CONDITION_CLEARS, cause, Takeover.NEVER)
    return Options(Action.NONE, cause=cause)        # disabled, 7 (Hold, no failsafe), unknown


def from_gf_action(value: int) -> Options:
    """Failsafe::fromGfActParam (GF_ACTION); unknown values warn, as PX4."""
    mode_change, cause = Clear.ON_MODE_CHANGE_OR_DISARM, Cause.GEOFENCE_BREACH
    if value == GF_NONE:
        return Options(Action.NONE, cause=cause)
    if value == GF_HOLD:
        return Options(Action.HOLD, mode_change, cause, Takeover.ALWAYS_MODE_SWITCH_ONLY)
    if value == GF_RETURN:
        return Options(Action.RTL, mode_change, cause)
    if value == GF_TERMINATE:
        return Options(Action.TERMINATE, Clear.NEVER, cause, Takeover.NEVER)
    if value == GF_LAND:
        return Options(Action.LAND, mode_change, cause)
    return Options(Action.WARN, cause=cause)


def from_battery_warning(value: int, warning: int) -> Options:
    """Failsafe::fromBatteryWarningActParam (COM_LOW_BAT_ACT at a battery warning level)."""
    if warning == WARNING_LOW:
        return Options(Action.WARN, cause=Cause.BATTERY_LOW)
    if warning == WARNING_CRITICAL:
        action = {BAT_RETURN: Action.RTL, BAT_RETURN_OR_LAND: Action.RTL,
                  BAT_LAND: Action.LAND}.get(value, Action.WARN)
        return Options(action, cause=Cause.BATTERY_CRITICAL)
    if warning == WARNING_EMERGENCY:
        action = {BAT_RETURN: Action.RTL, BAT_RETURN_OR_LAND: Action.LAND,
                  BAT_LAND: Action.LAND}.get(value, Action.WARN)
        return Options(action, cause=Cause.BATTERY_EMERGENCY)
    return Options(Action.NONE)


def from_offboard_loss_act(value: int) -> tuple[Action, FlightMode | None]:
    """Failsafe::fromOffboardLossActParam (COM_OBL_RC_ACT): the action and the mode the
    fallback checks continue with (None for Disarm)."""
    return {
        OBL_ALTITUDE: (Action.FALLBACK_ALTCTRL, FlightMode.ALTITUDE),
        OBL_STABILIZED: (Action.FALLBACK_STAB, FlightMode.STABILIZED),
        OBL_RETURN: (Action.RTL, FlightMode.RETURN),
        OBL_LAND: (Action.LAND, FlightMode.LAND),
        OBL_HOLD: (Action.HOLD, FlightMode.HOLD),
        OBL_TERMINATE: (Action.TERMINATE, FlightMode.TERMINATION),
        OBL_DISARM: (Action.DISARM, None),
    }.get(value, (Action.FALLBACK_POSCTRL, FlightMode.POSITION))


def from_sec_fs_act(value: int) -> Options:
    """SEC_FS_ACT: 1 warning, 2 hold, 3 land (as PX4's GF_ACTION Hold and Land)."""
    cause, mode_change = Cause.SECTOR_STABILITY, Clear.ON_MODE_CHANGE_OR_DISARM
    if value == SEC_WARNING:
        return Options(Action.WARN, cause=cause)
    if value == SEC_HOLD:
        return Options(Action.HOLD, mode_change, cause, Takeover.ALWAYS_MODE_SWITCH_ONLY)
    if value == SEC_LAND:
        return Options(Action.LAND, mode_change, cause)
    return Options(Action.NONE, cause=cause)


def mode_from_action(action: Action, user_mode):
    """FailsafeBase::modeFromAction: the mode an action flies (the user's for the others)."""
    return _MODE_OF_ACTION.get(action, user_mode)


_MODE_OF_ACTION = {
    Action.FALLBACK_POSCTRL: FlightMode.POSITION, Action.FALLBACK_ALTCTRL: FlightMode.ALTITUDE,
    Action.FALLBACK_STAB: FlightMode.STABILIZED, Action.HOLD: FlightMode.HOLD, Action.RTL: FlightMode.RETURN,
    Action.LAND: FlightMode.LAND, Action.DESCEND: FlightMode.DESCEND,
    Action.TERMINATE: FlightMode.TERMINATION,
}
