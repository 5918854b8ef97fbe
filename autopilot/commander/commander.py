"""The Commander: failsafe conditions in, the mode to fly out, once per control step.

It keeps PX4's two modes apart: the **user's mode** (what the user, a mission or the
navigator chose: PX4's user intended mode, reported as CURRENT_MODE.intended_custom_mode)
and the **mode flown** (the user's, or the one a failsafe imposes: PX4's nav_state). Each
:meth:`Commander.update` reads the monitors (:mod:`.monitors`), sets the condition flags and
runs the failsafe state machine (:mod:`.failsafe`, :mod:`.framework`). Arming checks refuse
to arm while a condition holds (:meth:`Commander.prearm_failure`, PX4's wording).

Pure: no clock, no sockets; the simulation time comes with each update and each input.
"""

from __future__ import annotations

from ..navigator.events import SEVERITY_CRITICAL, SEVERITY_INFO, SEVERITY_WARNING
from ..navigator.modes import FlightMode
from ..state_source import ALL_VALID, Validity
from . import actions as A
from . import requirements as R
from .actions import Action, Cause, mode_from_action
from .config import CommanderConfig
from .failsafe import RC_IN_MODE_DISABLED, Failsafe
from .failures import TYPE_OFF, UNIT_RC_SIGNAL, InjectedFailures
from .monitors import Battery, BatteryReading, Datalink, Persistent, SectorWatch

# FAILSAFE_CONDITION bits (the dialect's FAILSAFE_STATUS.conditions)
COND_GCS_LOST, COND_OFFBOARD_LOST, COND_MANUAL_CONTROL_LOST = 1, 2, 4
COND_BATTERY_LOW, COND_BATTERY_CRITICAL, COND_BATTERY_EMERGENCY, COND_BATTERY_UNHEALTHY = 8, 16, 32, 64
COND_GEOFENCE, COND_POSITION_INVALID, COND_ALTITUDE_INVALID, COND_ATTITUDE_INVALID = 128, 256, 512, 1024
COND_SECTOR_VIOLATED = 2048
_BATTERY_BITS = {A.WARNING_LOW: COND_BATTERY_LOW, A.WARNING_CRITICAL: COND_BATTERY_CRITICAL,
                 A.WARNING_EMERGENCY: COND_BATTERY_EMERGENCY}

_POSITION = R.INVALID_LOCAL_POSITION | R.INVALID_LOCAL_POSITION_RELAXED | R.INVALID_GLOBAL_POSITION
_ATTITUDE = R.INVALID_ANGULAR_VELOCITY | R.INVALID_ATTITUDE


class Commander:
    """Failsafe conditions, actions and arming checks of one vehicle (see the module doc).

    Inputs between steps: :meth:`gcs_heartbeat`, :meth:`battery_status`; per step:
    :meth:`update`, which returns the mode to fly. What the ground station should be told
    queues in :attr:`notices` as ``(MAV_SEVERITY, text)``.
    """

    def __init__(self, config: CommanderConfig = CommanderConfig(), sector_estimates=(), gains=()):
        self.config = config
        self.failsafe = Failsafe(config)
        self.flags = self.failsafe.flags
        self.notices: list[tuple[int, str]] = self.failsafe.notices
        self.datalink = Datalink()
        self.battery = Battery()
        self.sector = SectorWatch(sector_estimates, gains)
        self.failures = InjectedFailures()
        self.user_mode = FlightMode.HOLD
        self.nav_mode = FlightMode.HOLD
        self.conditions = 0                     # COND_* bits
        self.geofence_reason: str | None = None
        self.version = 0                        # changes whenever the reported status changes
        self._position_lost = Persistent()
        self._altitude_lost = Persistent()
        self._sector_held = Persistent()
        self._manual_control_seen = False
        self._signature = 0

    def configure(self, config: CommanderConfig) -> None:
        self.config = config
        self.failsafe.configure(config)

    def set_gains(self, gains) -> None:
        """The loop gains k in Loop order (the stability failsafe's Corollary 1 test)."""
        self.sector.gains = list(gains)

    # -- inputs ----------------------------------------------------------------------------
    def gcs_heartbeat(self, t_s: float) -> None:
        """A HEARTBEAT from a MAV_TYPE_GCS sender arrived at simulation time ``t_s``."""
        self.datalink.heartbeat(t_s, self.notices)

    def battery_status(self, t_s: float, reading: BatteryReading) -> None:
        self.battery.report(t_s, reading)

    # -- the step --------------------------------------------------------------------------
    def update(self, t_s: float, armed: bool, user_mode: FlightMode, user_mode_updated: bool = False,
               valid: Validity = ALL_VALID, offboard_fresh: bool = False,
               manual_control_age_s: float | None = None, geofence_reason: str | None = None,
               mission_available: bool = False, mission_finished: bool = False):
        """One step at simulation time ``t_s``; returns the mode to fly (:attr:`nav_mode`).

        ``manual_control_age_s``: seconds since the last manual-control input (None: none
        yet); ``geofence_reason``: why the vehicle is outside its fence, or None.
        """
        c, f, notices = self.config, self.flags, self.notices
        dl = self.datalink
        dl.update(t_s, c.dl_loss_t_s, notices)
        battery = self.battery
        battery.update(t_s, armed, c.bat_low_thr, c.bat_crit_thr, c.bat_emergen_thr, notices)
        bits = 0
        invalid = 0
        if valid is not ALL_VALID:
            if not valid.attitude:
                invalid |= _ATTITUDE
                bits |= COND_ATTITUDE_INVALID
            if self._position_lost.update(t_s, not (valid.horizontal_position and valid.horizontal_velocity),
                                          c.pos_fs_delay_s):
                invalid |= _POSITION
                bits |= COND_POSITION_INVALID
            if self._altitude_lost.update(t_s, not valid.vertical, c.pos_fs_delay_s):
                invalid |= R.INVALID_LOCAL_ALTITUDE
                bits |= COND_ALTITUDE_INVALID
        elif self._position_lost.since_s is not None or self._altitude_lost.since_s is not None:
            self._position_lost.update(t_s, False, 0.0)
            self._altitude_lost.update(t_s, False, 0.0)
        if not mission_available:
            invalid |= R.MISSION_MISSING
        f.offboard_lost = not offboard_fresh
        if not offboard_fresh:
            invalid |= R.OFFBOARD_SIGNAL_LOST
            if user_mode is FlightMode.OFFBOARD:
                bits |= COND_OFFBOARD_LOST
        f.invalid = invalid
        if dl.lost and dl.last_heartbeat_s is not None:
            f.gcs_connection_lost = True
            bits |= COND_GCS_LOST
        else:
            f.gcs_connection_lost = False
        f.manual_control_lost = lost = self._manual_control_lost(manual_control_age_s)
        if lost and self._manual_control_seen:
            bits |= COND_MANUAL_CONTROL_LOST
        if battery.warning:
            f.battery_warning = battery.warning
            bits |= _BATTERY_BITS.get(battery.warning, 0)
        else:
            f.battery_warning = 0
        f.battery_unhealthy = battery.unhealthy
        if battery.unhealthy:
            bits |= COND_BATTERY_UNHEALTHY
        if geofence_reason is not None or self.geofence_reason is not None:
            self._geofence(geofence_reason)
            if geofence_reason is not None:
                bits |= COND_GEOFENCE
        violated = armed and self.sector.update()
        if violated or self._sector_held.since_s is not None:
            f.sector_violated = self._sector_held.update(t_s, violated, c.sec_fs_t_s)
            if f.sector_violated:
                bits |= COND_SECTOR_VIOLATED
        f.mission_finished = mission_finished
        fs = self.failsafe
        self.user_mode = user_mode = fs.update(t_s, armed, user_mode, user_mode_updated, invalid)
        self.nav_mode = user_mode if fs.selected <= Action.WARN else mode_from_action(fs.selected, user_mode)
        self.conditions = bits
        if bits or fs.selected or self._signature:
            self._update_signature(bits)
        return self.nav_mode

    def _manual_control_lost(self, age_s: float | None) -> bool:
        c = self.config
        if c.rc_in_mode == RC_IN_MODE_DISABLED:
            return False
        lost = age_s is None or age_s > c.rc_loss_t_s or (
            len(self.failures) > 0 and self.failures.active(UNIT_RC_SIGNAL) == TYPE_OFF)
        if lost and self._manual_control_seen and not self.flags.manual_control_lost:
            self.notices.append((SEVERITY_CRITICAL, "Manual control lost"))
        self._manual_control_seen |= not lost
        return lost

    def _geofence(self, reason: str | None) -> None:
        """(The geofence reports a breach that starts or ends itself.)"""
        self.geofence_reason = reason
        self.flags.geofence_breached = reason is not None

    def _update_signature(self, bits: int) -> None:
        fs = self.failsafe
        signature = (int(fs.selected) | int(fs.delayed_action) << 4 | int(fs.cause) << 8
                     | int(fs.user_takeover_active) << 13 | bits << 14 | len(self.failures) << 30)
        if signature != self._signature:
            self._signature = signature
            self.version += 1

    # -- what others read ------------------------------------------------------------------
    @property
    def action(self) -> Action:
        return self.failsafe.selected

    @property
    def in_failsafe(self) -> bool:
        return self.failsafe.in_failsafe

    @property
    def terminated(self) -> bool:
        return self.failsafe.selected is Action.TERMINATE

    @property
    def cause(self) -> Cause:
        return self.failsafe.cause

    def failures_changed(self) -> None:
        """An injected failure was recorded (FAILSAFE_STATUS is sent again at once)."""
        self.version += 1

    def takeover_allowed(self) -> bool:
        """Would a user's mode change now take over from the failsafe (or is there none)?"""
        return self.failsafe.takeover_allowed()

    def can_run(self, mode: FlightMode) -> bool:
        return R.can_run(mode, self.flags.invalid)

    def mode_refused(self, mode: FlightMode) -> str | None:
        """PX4's refusal of a mode switch the state cannot support, or None."""
        if R.can_run(mode, self.flags.invalid & ~(R.MISSION_MISSING | R.OFFBOARD_SIGNAL_LOST)):
            return None
        return f"Switching to {mode.value} is currently not possible"

    def prearm_failure(self, user_mode: FlightMode) -> str | None:
        """Why arming is refused now (PX4's pre-arm wording), or None."""
        f, c = self.flags, self.config
        if self.terminated:
            return "Preflight Fail: flight termination active (restart the simulation)"
        if f.battery_unhealthy:
            return "Preflight Fail: Battery unhealthy"
        if f.battery_warning >= A.WARNING_CRITICAL:
            return "Preflight Fail: Low battery"
        if f.gcs_connection_lost and c.dll_act != A.LINK_DISABLED:
            return "Preflight Fail: No connection to the ground control station"
        if f.geofence_breached and c.gf_action != A.GF_NONE:
            return "Preflight Fail: Vehicle outside geofence"
        if f.sector_violated and c.sec_fs_act != A.SEC_OFF:
            return "Preflight Fail: sector stability violated"
        why = R.why_not(user_mode, f.invalid & ~(R.MISSION_MISSING | R.OFFBOARD_SIGNAL_LOST))
        return None if why is None else f"Preflight Fail: {why}"

    def take_notices(self) -> list[tuple[int, str]]:
        notices = list(self.notices)
        self.notices.clear()
        return notices

    def reset(self) -> None:
        """The simulator restarted: everything starts again as at boot (injected failures too)."""
        estimates, gains = self.sector.estimates, self.sector.gains
        self.__init__(self.config, estimates, gains)


__all__ = ["Commander", "BatteryReading", "SEVERITY_INFO", "SEVERITY_WARNING"]
