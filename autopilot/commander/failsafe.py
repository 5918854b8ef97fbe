"""Which conditions fail and what each asks for: PX4's Failsafe::checkStateAndMode.

The condition flags (:class:`Flags`) are set by the commander each step from its
monitors; :class:`Failsafe` turns the failing ones into actions with PX4's parameters:

| condition | parameter | PX4 rule kept |
|---|---|---|
| manual control (RC) lost | NAV_RCL_ACT | not with COM_RC_IN_MODE 4, not in COM_RCL_EXCEPT modes, not if lost at arming until regained |
| GCS connection lost | NAV_DLL_ACT | only armed, not when landing, not in COM_DLL_EXCEPT modes |
| both links lost after a finished mission | (RTL) | only with RC disabled/excepted and NAV_DLL_ACT 0 |
| geofence breached | GF_ACTION | |
| battery unhealthy | (disarm within COM_SPOOLUP_TIME of arming, else warn) | |
| sector stability violated | SEC_FS_ACT | this vehicle's own |
| battery low / critical / emergency | COM_LOW_BAT_ACT | a warning level no worse than at arming only warns |
| the user's mode cannot run (offboard lost, position invalid, ...) | COM_OBL_RC_ACT, NAV_RCL_ACT | the mode fallback, last |
"""

from __future__ import annotations

from ..navigator.modes import FlightMode
from . import actions as A
from .actions import Action, Cause, Options, Takeover
from .config import CommanderConfig
from .framework import Framework
from .requirements import REQUIREMENTS, can_run

(ID_RC, ID_DLL, ID_MISSION_LINKS, ID_GEOFENCE, ID_BATTERY_UNHEALTHY, ID_SECTOR, ID_BATTERY_LOW,
 ID_BATTERY_CRITICAL, ID_BATTERY_EMERGENCY, ID_MODE_FALLBACK) = range(10)

_BATTERY_IDS = {A.WARNING_LOW: ID_BATTERY_LOW, A.WARNING_CRITICAL: ID_BATTERY_CRITICAL,
                A.WARNING_EMERGENCY: ID_BATTERY_EMERGENCY}

_MANUAL_FALLBACKS = frozenset({Action.FALLBACK_POSCTRL, Action.FALLBACK_ALTCTRL, Action.FALLBACK_STAB})

# COM_DLL_EXCEPT / COM_RCL_EXCEPT bits (LinkLossExceptionBits)
EXCEPT_MISSION, EXCEPT_AUTO_MODES, EXCEPT_OFFBOARD = 1, 2, 4
_AUTO_MODES = frozenset({FlightMode.HOLD, FlightMode.TAKEOFF, FlightMode.LAND, FlightMode.RETURN,
                         FlightMode.DESCEND})

RC_IN_MODE_DISABLED = 4


class Flags:
    """PX4's failsafe_flags: the conditions of one step (one instance, rewritten each step)."""

    __slots__ = ("manual_control_lost", "gcs_connection_lost", "offboard_lost", "battery_warning",
                 "battery_unhealthy", "geofence_breached", "sector_violated", "mission_finished",
                 "invalid")

    def __init__(self):
        self.manual_control_lost = True         # no manual control input (none yet: lost)
        self.gcs_connection_lost = False
        self.offboard_lost = True
        self.battery_warning = A.WARNING_NONE
        self.battery_unhealthy = False
        self.geofence_breached = False
        self.sector_violated = False
        self.mission_finished = False
        self.invalid = 0                        # requirements.INVALID_* bits


def ignored(user_mode, exceptions: int) -> bool:
    """Failsafe::isFailsafeIgnored (COM_DLL_EXCEPT, COM_RCL_EXCEPT)."""
    if user_mode is FlightMode.MISSION:
        return bool(exceptions & EXCEPT_MISSION)
    if user_mode in _AUTO_MODES:
        return bool(exceptions & EXCEPT_AUTO_MODES)
    if user_mode is FlightMode.OFFBOARD:
        return bool(exceptions & EXCEPT_OFFBOARD)
    return False


class Failsafe(Framework):
    """PX4's Failsafe: the conditions of :class:`Flags` with this vehicle's parameters."""

    def __init__(self, config: CommanderConfig = CommanderConfig()):
        super().__init__(config.fail_act_t_s)
        self.flags = Flags()
        self._armed_s: float | None = None
        self._was_armed = False
        self._manual_control_lost_at_arming = False
        self._battery_warning_at_arming = A.WARNING_NONE
        self.configure(config)

    def configure(self, config: CommanderConfig) -> None:  # type: ignore[override]
        """New parameters: the action templates are rebuilt, the state kept."""
        if getattr(self, "config", None) is None or config.fail_act_t_s != self.config.fail_act_t_s:
            super().configure(config.fail_act_t_s)
        self.config = c = config
        self._rc = A.from_link_loss_act(c.rcl_act, Cause.MANUAL_CONTROL_LOSS)
        self._dll = A.from_link_loss_act(c.dll_act, Cause.GCS_CONNECTION_LOSS)
        self._gf = A.from_gf_action(c.gf_action)
        self._sec = A.from_sec_fs_act(c.sec_fs_act)
        self._links_rtl = Options(Action.RTL)
        self._unhealthy_spoolup = Options(Action.DISARM)
        self._unhealthy = Options(Action.WARN, cause=Cause.BATTERY_UNHEALTHY)
        self._battery = {(act, level): A.from_battery_warning(act, level)
                         for act in {c.low_bat_act, A.BAT_WARNING} for level in _BATTERY_IDS}
        self._fallbacks = {action: Options(action, takeover=Takeover.ALWAYS) for action in Action}

    def check_state_and_mode(self, t_s: float, armed: bool, user_mode) -> None:
        f, c = self.flags, self.config
        self._update_arming_state(t_s, armed)
        if not f.manual_control_lost:
            self._manual_control_lost_at_arming = False
        if (f.manual_control_lost and c.rc_in_mode != RC_IN_MODE_DISABLED
                and not self._manual_control_lost_at_arming
                and not (c.rcl_except and ignored(user_mode, c.rcl_except))):
            self.fail(ID_RC, self._rc)
        if (f.gcs_connection_lost and c.dll_act != A.LINK_DISABLED and armed
                and user_mode is not FlightMode.LAND and not (c.dll_except and ignored(user_mode, c.dll_except))):
            self.fail(ID_DLL, self._dll)
        if (user_mode is FlightMode.MISSION and f.mission_finished and f.gcs_connection_lost
                and c.dll_act == A.LINK_DISABLED
                and (c.rc_in_mode == RC_IN_MODE_DISABLED or ignored(user_mode, c.rcl_except))):
            self.fail(ID_MISSION_LINKS, self._links_rtl)
        if f.geofence_breached:
            self.fail(ID_GEOFENCE, self._gf)
        if f.battery_unhealthy:
            in_spoolup = self._armed_s is not None and t_s < self._armed_s + c.spoolup_time_s
            self.fail(ID_BATTERY_UNHEALTHY, self._unhealthy_spoolup if in_spoolup else self._unhealthy)
        if f.sector_violated and c.sec_fs_act != A.SEC_OFF:
            self.fail(ID_SECTOR, self._sec)
        level = f.battery_warning
        if level in _BATTERY_IDS:
            act = c.low_bat_act if level > self._battery_warning_at_arming else A.BAT_WARNING
            self.fail(_BATTERY_IDS[level], self._battery[act, level])
        fallback = self.check_mode_fallback(user_mode)
        if fallback is not Action.NONE:
            self.fail(ID_MODE_FALLBACK, self._fallbacks[fallback])

    def might_fail(self, armed: bool, user_mode, invalid: int) -> bool:
        f = self.flags
        return bool(f.gcs_connection_lost or f.geofence_breached or f.battery_unhealthy
                    or (f.sector_violated and self.config.sec_fs_act != A.SEC_OFF)
                    or f.battery_warning or armed != self._was_armed
                    or f.manual_control_lost != self._manual_control_lost_at_arming
                    or REQUIREMENTS[user_mode] & invalid)

    def _update_arming_state(self, t_s: float, armed: bool) -> None:
        f = self.flags
        if armed and not self._was_armed:
            self._armed_s = t_s
            self._manual_control_lost_at_arming = f.manual_control_lost
            self._battery_warning_at_arming = f.battery_warning
        elif not armed:
            self._manual_control_lost_at_arming = f.manual_control_lost
            self._armed_s = None
        self._was_armed = armed

    def check_mode_fallback(self, user_mode) -> Action:
        """Failsafe::checkModeFallback: offboard loss, then modes that cannot run."""
        f, invalid = self.flags, self.flags.invalid
        action = Action.NONE
        if f.offboard_lost and user_mode is FlightMode.OFFBOARD:
            action, user_mode = A.from_offboard_loss_act(self.config.obl_rc_act)
            if action is Action.DISARM:
                return action
        if user_mode is FlightMode.POSITION and not can_run(user_mode, invalid):
            action, user_mode = Action.FALLBACK_ALTCTRL, FlightMode.ALTITUDE
        if user_mode is FlightMode.ALTITUDE and not can_run(user_mode, invalid):
            action, user_mode = Action.FALLBACK_STAB, FlightMode.STABILIZED
        if f.manual_control_lost and action in _MANUAL_FALLBACKS:
            action = self._rc.action
        if not can_run(user_mode, invalid):
            action = Action.RTL
        return action
