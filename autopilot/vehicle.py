"""The vehicle's own logic between the MAVLink adapter and the control law.

Arming and pre-arm checks, the navigator (modes, missions, offboard), a
scripted flight, lockstep bookkeeping (a duplicate sensor sample gets the
cached answer, time going backwards means the simulator restarted), sensor
health, the battery, gain changes guarded by Corollary 1 and the sector
monitor's status transitions. No sockets and no clock: the adapter feeds
sensor samples with their simulation time and reads back rotor commands,
events and state.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mavkit.geo import PX4_SITL_HOME

from .battery import Battery
from .core import (ControlOutput, FlightController, Loop, PositionRateSetpoint, PositionSetpoint,
                   SectorReport, Status, VehicleState, corollary1)
from .flights import Flight, start_at_hover
from .geofence import Geofence, GeofenceConfig
from .navigator.config import NavigatorConfig
from .navigator.events import LandedState, NavEvent, StatusText
from .navigator.manual import RC_IN_MODES_WITH_MAVLINK, ManualConfig, sticks_from_manual_control
from .navigator.mission_items import MissionItem
from .navigator.modes import MODES, FlightMode, mode_info
from .navigator.navigator import Navigator
from .navigator.offboard import OffboardSetpoint
from .navigator.speed import navigator_speed_m_s
from .params import ParamStore

SEVERITY_CRITICAL, SEVERITY_WARNING, SEVERITY_INFO = 2, 4, 6
LOOP_NAMES = ("angular momentum (k_yw)", "attitude (k_eta)", "velocity (k_vI)", "position (k_zeta)")
GAIN_LOOPS = {"ATT_K_YW": Loop.ANGULAR_MOMENTUM, "ATT_K_ETA": Loop.ATTITUDE,
              "POS_K_VI": Loop.VELOCITY, "POS_K_ZETA": Loop.POSITION,
              "MPC_XY_P": Loop.POSITION}          # PX4's name for POS_K_ZETA
RECOVERED_MARGIN = 0.95
"""A loop announced violated is announced recovered once its margin -k a is below this
(hysteresis: a margin wandering about 1 would otherwise flood the ground station)."""
FLYING = (LandedState.IN_AIR, LandedState.TAKEOFF, LandedState.LANDING)
RCL_ACTION_MODES = {1: FlightMode.HOLD, 2: FlightMode.RETURN, 3: FlightMode.LAND}
"""NAV_RCL_ACT values that switch mode (5 Terminate and 6 Disarm stop the motors)."""
RCL_EXCEPT_MODES = {1: (FlightMode.MISSION,),
                    2: (FlightMode.HOLD, FlightMode.TAKEOFF, FlightMode.LAND, FlightMode.RETURN),
                    4: (FlightMode.OFFBOARD,)}
"""COM_RCL_EXCEPT bits and the modes where each ignores the loss of the sticks."""


@dataclass(frozen=True, slots=True)
class Event:
    """Something the ground station should be told (a STATUSTEXT)."""

    severity: int       # MAV_SEVERITY
    text: str


class Vehicle:
    """One vehicle's logic, fed by its adapter: one :meth:`control` + :meth:`finish_step`
    (or :meth:`on_sensors`) per sensor sample, commands in between.

    Owns the parameter table, the control law (:class:`~autopilot.core.FlightController`),
    the sector-stability monitor, the navigator, the battery reading and the arming state.
    Commands answer None when accepted, else the reason (the adapter turns it into DENIED
    and a STATUSTEXT); what the ground station should be told queues as events.
    """

    def __init__(self, params: ParamStore, flight: Flight | None = None, sysid: int = 1,
                 home: tuple[float, float, float] = PX4_SITL_HOME):
        self.params, self.flight, self.sysid = params, flight, sysid
        self.config = params.controller_config()
        self.controller = FlightController(self.config)
        self.monitor = params.stability_monitor()
        self.navigator = Navigator(self.params.build(NavigatorConfig), origin=home)
        self.geofence = Geofence(self.params.build(GeofenceConfig), origin=home)
        self.navigator.configure_manual(self._manual_config())
        self.battery = Battery(self.config.m_kg)
        self.mission_items: list[MissionItem] = []
        self.armed = False
        self.time_us: int | None = None
        self.state: VehicleState | None = None
        self.output: ControlOutput | None = None
        self.sensors_healthy = False
        self.events: list[Event] = []
        self.nav_events: list[NavEvent] = []
        self._thrust_cmd_N: np.ndarray | None = None
        self._statuses: tuple[Status, ...] | None = None
        self._announced_violated: set[Loop] = set()
        self._unfinished_dt_s: float | None = None
        self._manual_control_was_fresh = False

    def _manual_config(self) -> ManualConfig:
        return replace(self.params.build(ManualConfig), collective_max_N=4.0 * self.config.Tmax_N)

    # -- lockstep ---------------------------------------------------------------------------
    def on_sensors(self, time_us: int, state: VehicleState) -> np.ndarray | None:
        """One control step at simulation time ``time_us``; returns rotor thrust commands
        (None while disarmed). A repeated time gets the same answer without a new step.
        The same as :meth:`control` then :meth:`finish_step`."""
        thrust = self.control(time_us, state)
        self.finish_step()
        return thrust

    def control(self, time_us: int, state: VehicleState) -> np.ndarray | None:
        """The part of :meth:`on_sensors` the answer needs: the navigator and the control
        law. :meth:`finish_step` must follow before the next step (the node sends the
        answer in between)."""
        if self.time_us is not None and time_us == self.time_us:
            return self._thrust_cmd_N
        dt = 0.0
        if self.time_us is not None and time_us < self.time_us:
            self._simulator_restarted()
        elif self.time_us is not None:
            dt = (time_us - self.time_us) * 1e-6
        first = self.time_us is None
        self.time_us, self.state = time_us, state
        self.sensors_healthy = True
        if first and self.flight is not None:
            self._start_flight(state)
        self._thrust_cmd_N = self._control(time_us * 1e-6, state)
        self._unfinished_dt_s = dt
        return self._thrust_cmd_N

    def finish_step(self) -> None:
        """The rest of the step :meth:`control` ran (nothing after a repeated time): the
        stability monitor on the step's loop signals and the battery."""
        dt, self._unfinished_dt_s = self._unfinished_dt_s, None
        if dt is None:
            return
        thrust = self._thrust_cmd_N
        if thrust is not None:              # the control law ran: self.output is this step's
            self.monitor.update(self.output.signals, self.output.closed_loops)
        self.battery.update(dt, None if thrust is None else sum(thrust.tolist()) / self.config.hover_thrust_N)
        self.geofence_breach()          # queues the STATUSTEXT of a breach that starts or ends

    def _control(self, t_s: float, state: VehicleState) -> np.ndarray | None:
        if self.flight is not None:
            if not self.armed:
                return None
            zeta_s, psi_s = self.flight.setpoint(t_s)
            setpoint = PositionSetpoint(zeta_s, psi_s)
        else:
            self._manual_control_loss(t_s)
            nav = self.navigator.step(t_s, state, self.armed)
            self.nav_events += nav.events
            self.events += [Event(e.severity, e.text) for e in nav.events if isinstance(e, StatusText)]
            if nav.disarm and self.armed:
                self._disarm("Disarmed: landed")
            if not self.armed:
                return None
            self.output = self.controller.step(state, nav.setpoint, self._speed_limit(nav))
            return self.output.thrust_cmd_N
        self.output = self.controller.step(state, setpoint)
        return self.output.thrust_cmd_N

    def _manual_control_loss(self, t_s: float) -> None:
        """The RC-loss failsafe, minimal, until the commander (autopilot/commander, PX4's
        failsafe framework) takes it over: when the sticks that were fresh get older than
        COM_RC_LOSS_T while armed, NAV_RCL_ACT (1 Hold, 2 Return, 3 Land, 5 Terminate and
        6 Disarm both stop the motors) unless COM_RCL_EXCEPT excepts the mode (bit 0
        Mission, 1 Hold/Takeoff/Land/Return, 2 Offboard). Sticks lost before arming do
        not count until they come back (PX4). Acts at once (no COM_FAIL_ACT_T hold)."""
        fresh = self.navigator.manual_fresh(t_s)
        lost, self._manual_control_was_fresh = self._manual_control_was_fresh and not fresh, fresh
        if not lost or not self.armed:
            return
        self.events.append(Event(SEVERITY_CRITICAL, "Manual control lost"))
        mode, excepted = self.navigator.mode, int(self.params.get("COM_RCL_EXCEPT"))
        if any(excepted & bit and mode in modes for bit, modes in RCL_EXCEPT_MODES.items()):
            return
        action = int(self.params.get("NAV_RCL_ACT"))
        if action in (5, 6):
            self.events.append(Event(SEVERITY_CRITICAL, "Failsafe: manual control lost, motors stopped"))
            self._disarm("Disarmed by failsafe")
        elif action in RCL_ACTION_MODES:
            self.events.append(Event(SEVERITY_CRITICAL, f"Failsafe: manual control lost, "
                                     f"{RCL_ACTION_MODES[action].value}"))
            self.navigator.impose(RCL_ACTION_MODES[action])

    def _speed_limit(self, nav) -> float | None:
        """The rate limiter's speed this step: the navigator's speeds (MPC_XY_CRUISE or
        DO_CHANGE_SPEED up to MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP/DN) along the line from the
        limiter's point to the setpoint (:mod:`.navigator.speed`); None (SP_V_MAX, the
        paper's v_max) where no navigator speed applies (offboard)."""
        if isinstance(nav.setpoint, PositionRateSetpoint):
            return self.navigator.config.xy_vel_max_m_s    # the sticks' own limits apply (manual.py)
        if not isinstance(nav.setpoint, PositionSetpoint):
            return None
        delta = np.subtract(nav.setpoint.zeta_s_ned_m, self.controller.conditioner.rate_limiter.value)
        return navigator_speed_m_s(self.navigator.config, nav.speed_limit_m_s, delta)

    def _start_flight(self, state: VehicleState) -> None:
        """A scripted flight starts airborne and armed, exactly as `sectorpilot verify` does."""
        start_at_hover(self.controller, self.monitor, state)
        self.armed = True
        self.events.append(Event(SEVERITY_INFO, f"Flying scripted flight '{self.flight.name}'"))

    def _simulator_restarted(self) -> None:
        self.armed = False
        self.output = None
        self.time_us = None
        rally = self.navigator.rally_points
        self.navigator = Navigator(self.navigator.config, self.origin)
        self.navigator.configure_manual(self._manual_config())
        if self.mission_items:
            self.navigator.set_mission(self.mission_items)
        self.navigator.set_rally_points(rally)
        self.events.append(Event(SEVERITY_WARNING, "Simulator restarted (time went backwards): disarmed"))

    def sensors_lost(self) -> None:
        """The adapter saw no sensor sample for too long (by its wall clock)."""
        if self.sensors_healthy:
            self.sensors_healthy = False
            self.events.append(Event(SEVERITY_CRITICAL, "Simulator link lost: sensors unhealthy"))

    # -- state the ground station sees -----------------------------------------------------------
    @property
    def armable(self) -> bool:
        return self.sensors_healthy and self.state is not None

    @property
    def mode(self) -> FlightMode:
        return self.navigator.mode

    @property
    def custom_mode(self) -> int:
        return mode_info(self.navigator.mode).custom_mode

    @property
    def standard_mode(self) -> int:
        return mode_info(self.navigator.mode).standard_mode

    @property
    def intended_custom_mode(self) -> int:
        return self.custom_mode

    @property
    def landed_state(self) -> int:
        return int(self.navigator.landed_state)

    @property
    def origin(self) -> tuple[float, float, float]:
        """The local NED origin (lat, lon, alt AMSL): positions are reported from it."""
        return self.navigator.home.origin

    @property
    def home(self) -> tuple[float, float, float]:
        """Home (lat, lon, alt AMSL): the return point and the reference of relative altitudes."""
        return self.navigator.home.geodetic

    @property
    def yaw_rad(self) -> float:
        return float(self.state.eta_rad[2]) if self.state is not None else 0.0

    @property
    def thrust_cmd_N(self) -> np.ndarray | None:
        """The rotor thrust commands of the last step (None while disarmed)."""
        return self._thrust_cmd_N

    @property
    def throttle_fraction(self) -> float:
        if self._thrust_cmd_N is None:
            return 0.0
        return float(np.sum(self._thrust_cmd_N)) / (4.0 * self.config.Tmax_N)

    def mission_progress(self) -> tuple[int, int, int]:
        """(current seq, number of items, MISSION_STATE) for MISSION_CURRENT."""
        total = len(self.mission_items)
        return (self.navigator.mission_current if total else 0), total, int(self.navigator.mission_state)

    @staticmethod
    def available_modes():
        return MODES

    def manual_control_age(self, t_s: float) -> float | None:
        """Seconds of simulation time since the last stick input (None: none yet)."""
        return self.navigator.manual.age_s(t_s)

    @property
    def manual_control_s(self) -> float | None:
        """Simulation time of the last stick input (None: none yet)."""
        return self.navigator.manual.received_s

    # -- commands (None: accepted, else the reason it was refused) --------------------------------
    def refuse(self, reason: str) -> None:
        self.events.append(Event(SEVERITY_WARNING, reason))

    def arm(self, force: bool = False) -> str | None:
        if self.armed:
            return None
        if not force and not self.armable:
            return "Arming denied: sensors unhealthy (no simulator data)"
        if not force:
            refused = self.navigator.arming_refusal((self.time_us or 0) * 1e-6)
            if refused:
                return refused
        if self.state is not None:
            on_ground = self.navigator.landed_state not in FLYING
            self.controller.reset(self.state, rotor_thrust_N=0.0 if on_ground else self.config.hover_thrust_N / 4)
        self.monitor.reset()
        self._statuses = None
        self._announced_violated = set()
        self.output = None                  # no loop closed until the first step
        self.armed = True
        self.events.append(Event(SEVERITY_INFO, "Armed"))
        return None

    def disarm(self, force: bool = False) -> str | None:
        if self.armed and not force and self.navigator.landed_state in (LandedState.IN_AIR, LandedState.LANDING):
            return "Disarm denied: flying (use force to kill)"
        self._disarm("Disarmed")
        return None

    def _disarm(self, text: str) -> None:
        if self.armed:
            self.armed = False
            self._thrust_cmd_N = None
            self.navigator.disarmed()
            self.events.append(Event(SEVERITY_INFO, text))

    def set_mode(self, mode: FlightMode) -> str | None:
        return self.navigator.set_mode(mode)

    def takeoff(self, alt_rel_m: float | None) -> str | None:
        return self.navigator.takeoff(alt_rel_m)

    def land(self) -> str | None:
        return self.navigator.land()

    def return_to_launch(self) -> str | None:
        return self.navigator.return_to_launch()

    def reposition(self, north_m: float, east_m: float, down_m: float, yaw_rad: float | None) -> str | None:
        return self.navigator.reposition(north_m, east_m, down_m, yaw_rad)

    def set_yaw(self, yaw_rad: float) -> str | None:
        return self.navigator.set_yaw(yaw_rad)

    def set_speed(self, speed_m_s: float) -> str | None:
        return self.navigator.set_speed(speed_m_s)

    def set_home(self, lat_lon_alt: tuple[float, float, float] | None) -> str | None:
        return self.navigator.set_home(*(lat_lon_alt or ()))

    def start_mission(self, first: int | None = None) -> str | None:
        return self.navigator.start_mission(first)

    def set_mission_current(self, seq: int) -> str | None:
        return self.navigator.set_current(seq)

    def set_mission(self, items: list[MissionItem]) -> str | None:
        refused = self.navigator.set_mission(items)
        if refused is None:
            self.mission_items = list(items)
        return refused

    def set_fence(self, items: list[MissionItem]) -> str | None:
        """A complete fence upload ([] clears it), or why it is refused (nothing changes)."""
        flying = self.state is not None and self.navigator.landed_state in FLYING
        return self.geofence.set_items(items, self.navigator.home.ned_m,
                                       self.state.zeta_ned_m if flying else None)

    def set_rally_points(self, items: list[MissionItem]) -> str | None:
        return self.navigator.set_rally_points(items)

    def geofence_breach(self) -> str | None:
        """Why the vehicle breaches its geofence now (GF_MAX_HOR_DIST, GF_MAX_VER_DIST, the
        uploaded areas; judged on the current position), or None; always None with GF_ACTION
        0 or before the first sensor sample. A breach that starts or ends queues a STATUSTEXT
        (CRITICAL "Geofence breached: <reason>", INFO "Geofence: inside again")."""
        if self.state is None:
            return None
        reason, news = self.geofence.check(self.state.zeta_ned_m, self.navigator.home.ned_m)
        if news is not None:
            self.events.append(Event(news.severity, news.text))
        return reason

    def manual_control(self, x: int, y: int, z: int, r: int) -> None:
        """MANUAL_CONTROL's axes (PX4's ranges, z 0..1000), now; ignored unless
        COM_RC_IN_MODE takes stick input from MAVLink (1, 2, 3)."""
        if int(self.params.get("COM_RC_IN_MODE")) in RC_IN_MODES_WITH_MAVLINK:
            self.navigator.manual_input((self.time_us or 0) * 1e-6, sticks_from_manual_control(x, y, z, r))

    def offboard_setpoint(self, sp: OffboardSetpoint) -> None:
        t_s = (self.time_us or 0) * 1e-6
        refused = self.navigator.offboard_setpoint(t_s, sp)
        if refused:
            self.refuse(refused)

    # -- parameters -------------------------------------------------------------------------
    def gain_guard(self, name: str, value: float) -> str | None:
        """Refuse a gain that the measured sector coefficient says would violate Corollary 1."""
        loop = GAIN_LOOPS.get(name)
        if loop is None:
            return None
        a = self.monitor.loops[loop].a
        if a is not None and corollary1(float(value), a) is Status.VIOLATED:
            return (f"{name} {value:g} refused: a = {a:.3g} needs k < {-1.0 / a:.3g} "
                    f"(Corollary 1); SEC_GAIN_GUARD 0 allows it")
        return None

    def on_param_change(self, name: str, value: float | int) -> None:
        """A parameter was set: every user of the table gets its new values now, so that any
        message handled after the PARAM_VALUE echo sees them (the node is single-threaded and
        runs a control step only between messages, so gains too change at the next step)."""
        self.config = self.params.controller_config()
        self.controller.configure(self.config)
        self.monitor.configure(*self.params.monitor_settings())
        self.navigator.configure(self.params.build(NavigatorConfig))
        self.geofence.configure(self.params.build(GeofenceConfig))
        self.navigator.configure_manual(self._manual_config())

    # -- monitor ----------------------------------------------------------------------------
    @property
    def running_loops(self) -> frozenset[Loop]:
        """The loops the control law closed in the last step (none disarmed): all four on a
        position setpoint, fewer in the manual and attitude modes (docs/control-law.md)."""
        if not self.armed or self.output is None:
            return frozenset()
        return self.output.closed_loops

    def sector_reports(self) -> tuple[SectorReport, ...]:
        """The four loops' reports (IDLE for a loop that is not running); queues a STATUSTEXT
        when a running loop turns violated, and when it has recovered: its margin back below
        :data:`RECOVERED_MARGIN`, so a margin hovering at 1 is not announced at every report."""
        reports = self.monitor.reports(self.controller.gains, self.running_loops)
        statuses = tuple(r.status for r in reports)
        previous, self._statuses = self._statuses, statuses
        if previous is None:
            return reports
        for r in reports:
            flagged = r.loop in self._announced_violated
            if r.status is Status.VIOLATED and not flagged:
                self._announced_violated.add(r.loop)
                self.events.append(Event(SEVERITY_WARNING, f"Sector: {LOOP_NAMES[r.loop]} violated "
                                         f"Corollary 1 (margin {r.margin:.2f})"))
            elif flagged and r.status is not Status.IDLE and (r.margin is None or r.margin < RECOVERED_MARGIN):
                self._announced_violated.discard(r.loop)
                self.events.append(Event(SEVERITY_INFO, f"Sector: {LOOP_NAMES[r.loop]} recovered"))
        return reports

    def take_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events

    def take_nav_events(self) -> list[NavEvent]:
        events, self.nav_events = self.nav_events, []
        return events
