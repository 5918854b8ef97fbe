"""The vehicle's own logic between the MAVLink adapter and the control law.

Arming and pre-arm checks, the commander (failsafes, failure injection: the mode a
failsafe imposes over the user's), the navigator (modes, missions, offboard), a
scripted flight, lockstep bookkeeping (a duplicate sensor sample gets the
cached answer, time going backwards means the simulator restarted), sensor
health, gain changes guarded by Corollary 1 and the sector monitor's status
transitions. No sockets and no clock: the adapter feeds sensor samples with their
simulation time (and the battery, GCS heartbeats) and reads back rotor commands,
events, state, and what to tell the simulator (:meth:`Vehicle.take_world_messages`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mavkit.geo import PX4_SITL_HOME
from mavkit.reset import ResetPose

from .commander import Action, BatteryReading, Commander, CommanderConfig, Failure, Verdict
from .commander.failures import LOCAL_UNITS, TYPE_OFF, UNIT_MAVLINK_SIGNAL, UNIT_RC_SIGNAL
from .commander.requirements import PREVENTS_ARMING
from .core import (ControlOutput, FlightController, Loop, PositionRateSetpoint, PositionSetpoint,
                   SectorReport, Status, VehicleState, corollary1)
from .flights import Flight, start_at_hover
from .geofence import Geofence, GeofenceConfig
from .navigator.config import NavigatorConfig
from .navigator.events import LandedState, MissionState, NavEvent, StatusText
from .navigator.manual import RC_IN_MODES_WITH_MAVLINK, ManualConfig, sticks_from_manual_control
from .navigator.mission_items import MissionItem
from .navigator.modes import MODES, FlightMode, mode_info
from .navigator.navigator import Navigator
from .navigator.offboard import OffboardSetpoint
from .navigator.speed import navigator_speed_m_s
from .params import ParamStore
from .params.definitions import SIM_PREFIX, STATE_SOURCE_ESTIMATOR
from .state_source import ALL_VALID, Validity

SEVERITY_CRITICAL, SEVERITY_WARNING, SEVERITY_INFO = 2, 4, 6
LOOP_NAMES = ("angular momentum (k_yw)", "attitude (k_eta)", "velocity (k_vI)", "position (k_zeta)")
GAIN_LOOPS = {"ATT_K_YW": Loop.ANGULAR_MOMENTUM, "ATT_K_ETA": Loop.ATTITUDE,
              "POS_K_VI": Loop.VELOCITY, "POS_K_ZETA": Loop.POSITION,
              "MPC_XY_P": Loop.POSITION}          # PX4's name for POS_K_ZETA
RECOVERED_MARGIN = 0.95
"""A loop announced violated is announced recovered once its margin -k a is below this
(hysteresis: a margin wandering about 1 would otherwise flood the ground station)."""
FLYING = (LandedState.IN_AIR, LandedState.TAKEOFF, LandedState.LANDING)
ESTIMATE_LAND_MARGIN_M = 1.5
"""Flying the estimate: the landing's floor lies this far below the ground estimated at
arming (more than the estimate's height wanders in a flight, ESTIMATE_V_M in the tests)."""
LOW_THRUST_SPEED_FRACTION = 0.5
"""Flying an estimate, the land detector takes for ground contact a collective below hover by
more than k_vI x this fraction of MPC_LAND_SPEED (the velocity loop asking to go down at half
the landing speed, and the vehicle not moving), with no vertical motion (PX4: LNDMC_LOW_T_THR)."""
_NOT_AFTER_DISARM = PREVENTS_ARMING | {FlightMode.TAKEOFF}
"""User modes not kept after a disarm (PX4: modes that prevent arming, and takeoff)."""


class EstimatorAnnouncer:
    """What of the estimator's state the ground station is told (STATUSTEXT), from its
    :class:`~autopilot.estimation.EstimatorStatus` at a modest rate: a change of the reason
    the estimate is not ready (numbers aside, so a countdown is not a change), each aiding
    sensor rejected by its innovation gate and fused again, and the horizontal position
    lost and regained."""

    SENSORS = {"gps": "GPS", "baro": "Barometer", "mag": "Magnetometer"}

    def __init__(self):
        self.reason_key: str | None = None
        self.rejected: set[str] = set()
        self.position_valid: bool | None = None

    def update(self, status) -> list[Event]:
        import re

        events = []
        key = re.sub(r"-?\d+(\.\d+)?", "#", status.reason)
        if key != self.reason_key:
            if status.reason:
                events.append(Event(SEVERITY_WARNING if self.reason_key == "" else SEVERITY_INFO,
                                    f"EKF: not ready: {status.reason.removeprefix('estimator: ')}"))
            elif self.reason_key is not None:
                events.append(Event(SEVERITY_INFO, "EKF: estimate ready"))
            self.reason_key = key
        for name, label in self.SENSORS.items():
            h = status.health[name]
            if h.rejected and name not in self.rejected:
                self.rejected.add(name)
                events.append(Event(SEVERITY_WARNING, f"EKF: {label} rejected: {h.reason}"))
            elif not h.rejected and name in self.rejected:
                self.rejected.discard(name)
                if h.fused:
                    events.append(Event(SEVERITY_INFO, f"EKF: {label} fused again"))
        valid = status.pos_horiz_valid
        if self.position_valid and not valid:
            events.append(Event(SEVERITY_CRITICAL, "EKF: horizontal position invalid "
                                "(no aiding for EKF2_NOAID_TOUT)"))
        elif self.position_valid is False and valid:
            events.append(Event(SEVERITY_INFO, "EKF: horizontal position valid"))
        if valid or self.position_valid is not None:
            self.position_valid = valid
        return events


@dataclass(frozen=True, slots=True)
class Event:
    """Something the ground station should be told (a STATUSTEXT)."""

    severity: int       # MAV_SEVERITY
    text: str


class Vehicle:
    """One vehicle's logic, fed by its adapter: one :meth:`control` + :meth:`finish_step`
    (or :meth:`on_sensors`) per sensor sample, commands in between.

    Owns the parameter table, the control law (:class:`~autopilot.core.FlightController`),
    the sector-stability monitor, the commander (:class:`~autopilot.commander.Commander`:
    failsafes, the battery as reported, injected failures), the navigator and the arming
    state. Two modes: :attr:`user_mode` (what the user, a mission or the navigator chose)
    and :attr:`mode` (what is flown: the user's, or the failsafe's). Commands answer None
    when accepted, else the reason (the adapter turns it into DENIED and a STATUSTEXT);
    what the ground station should be told queues as events.
    """

    def __init__(self, params: ParamStore, flight: Flight | None = None, sysid: int = 1,
                 home: tuple[float, float, float] = PX4_SITL_HOME):
        self.params, self.flight, self.sysid = params, flight, sysid
        self._ground_down_m: float | None = None     # flying the estimate: the ground at arming
        self.config = params.controller_config()
        self.controller = FlightController(self.config)
        self.monitor = params.stability_monitor()
        self.navigator = Navigator(self._navigator_config(), origin=home)
        self.geofence = Geofence(self.params.build(GeofenceConfig), origin=home)
        self.navigator.configure_manual(self._manual_config())
        self.commander = Commander(params.build(CommanderConfig),
                                   [self.monitor.loops[loop] for loop in Loop],
                                   [self.controller.gains[loop] for loop in Loop])
        self._estimator = None
        self.estimator_events = EstimatorAnnouncer()
        self._home_valid = False
        self.user_mode = FlightMode.HOLD        # PX4's user intended mode
        self.valid: Validity = ALL_VALID
        self.world_messages: list = []          # for the simulator: Failure, (SIM_* name, value)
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
        self._user_mode_updated = False
        self._mode_after_disarm = FlightMode.HOLD
        self._failsafe_action = Action.NONE     # the commander's action in the last step
        self._controlled = False
        self.reset_pending: ResetPose | None = None     # asked of the simulator, not answered yet
        self._reset_params = False                      # ... with the parameters back to their start values
        self._start_params = {d.name: params.get(d.name) for d in params.definitions}

    def _navigator_config(self) -> NavigatorConfig:
        config = replace(self.params.build(NavigatorConfig), velocity_tau_s=self.config.m_kg / self.config.k_vI)
        if self.uses_estimator and self._ground_down_m is not None:
            # the landing's floor below the ground as estimated at arming: the estimate's height
            # wanders with the receiver's (docs/estimation.md), so a landing goes on down
            # until the land detector says touchdown, as PX4's does
            config = replace(config, ground_down_m=self._ground_down_m + ESTIMATE_LAND_MARGIN_M)
        return config

    def _latch_ground(self) -> None:
        """Flying the estimate, arming: the ground is where the estimate stands now."""
        self._ground_down_m = float(self.state.zeta_ned_m[2])
        # home's height is the ground's, as PX4 sets home at arming: relative altitudes and the
        # return's descent are taken from where the estimate stood (after a reset the
        # receiver's error has moved the estimated ground away from the origin's height)
        north, east, _ = self.navigator.home.ned_m.tolist()
        self.navigator.home.set_ned((north, east, self._ground_down_m))
        self.navigator.configure(self._navigator_config())
        self.navigator.detector.ground_down_m = self._ground_down_m

    def _manual_config(self) -> ManualConfig:
        return replace(self.params.build(ManualConfig), collective_max_N=4.0 * self.config.Tmax_N)

    # -- lockstep ---------------------------------------------------------------------------
    def on_sensors(self, time_us: int, state: VehicleState, valid: Validity = ALL_VALID) -> np.ndarray | None:
        """One control step at simulation time ``time_us``; returns rotor thrust commands
        (None while disarmed). A repeated time gets the same answer without a new step.
        The same as :meth:`control` then :meth:`finish_step`."""
        thrust = self.control(time_us, state, valid)
        self.finish_step()
        return thrust

    def control(self, time_us: int, state: VehicleState, valid: Validity = ALL_VALID) -> np.ndarray | None:
        """The part of :meth:`on_sensors` the answer needs: the commander, the navigator and
        the control law, on ``state`` of which ``valid`` says what can be trusted.
        :meth:`finish_step` must follow before the next step (the node sends the answer in
        between)."""
        if self.time_us is not None and time_us == self.time_us:
            return self._thrust_cmd_N
        dt = 0.0
        if self.time_us is not None and time_us < self.time_us:
            self._simulator_restarted()
        elif self.time_us is not None:
            dt = (time_us - self.time_us) * 1e-6
        first = self.time_us is None
        self.time_us, self.state, self.valid = time_us, state, valid
        self.sensors_healthy = True
        if first and self.flight is not None:
            self._start_flight(state)
        self._thrust_cmd_N = self._control(time_us * 1e-6, state)
        self._unfinished_dt_s = dt
        return self._thrust_cmd_N

    def finish_step(self) -> None:
        """The rest of the step :meth:`control` ran (nothing after a repeated time): the
        stability monitor on the step's loop signals."""
        dt, self._unfinished_dt_s = self._unfinished_dt_s, None
        if dt is None:
            return
        if self._controlled:                # the control law ran: self.output is this step's
            self.monitor.update(self.output.signals, self.output.closed_loops)

    def _control(self, t_s: float, state: VehicleState) -> np.ndarray | None:
        self._controlled = False
        if self.flight is not None:
            if not self.armed:
                return None
            zeta_s, psi_s = self.flight.setpoint(t_s)
            self.output = self.controller.step(state, PositionSetpoint(zeta_s, psi_s))
            self._controlled = True
            return self.output.thrust_cmd_N
        nav_mode = self._commander_step(t_s)
        flying_user_mode = nav_mode is self.user_mode
        low_thrust = None
        if self.uses_estimator:         # the estimate's height wanders: PX4's land detection
            if not self.armed:          # disarmed is on the ground (the vehicle starts there)
                self.navigator.detector.hold_on_ground(state)
            out = self.output if self.armed else None
            margin = LOW_THRUST_SPEED_FRACTION * self.config.k_vI * self.navigator.config.land_speed_m_s
            low_thrust = out is not None and out.T_c_N < self.config.hover_thrust_N - margin
        nav = self.navigator.step(t_s, state, self.armed, self.valid, low_thrust)
        if flying_user_mode and self.navigator.mode is not self.user_mode:
            self._user_mode_changed()           # the navigator's own (takeoff done, mission RTL)
        self.nav_events += nav.events
        self.events += [Event(e.severity, e.text) for e in nav.events if isinstance(e, StatusText)]
        if nav.disarm and self.armed:
            self._disarm("Disarmed: landed")
        if not self.armed:
            return None
        if self.commander.terminated:
            return np.zeros(4)                  # flight termination: the motors stop
        self.output = self.controller.step(state, nav.setpoint, self._speed_limit(nav))
        self._controlled = True
        return self.output.thrust_cmd_N

    def _commander_step(self, t_s: float) -> FlightMode:
        """The commander's verdict this step: the mode to fly, imposed on the navigator."""
        nav = self.navigator
        c = self.commander
        nav_mode = c.update(t_s, self.armed, self.user_mode, self._user_mode_updated, self.valid,
                            nav.offboard_fresh(t_s), nav.manual.age_s(t_s),
                            self.geofence_breach(), nav.mission.total > 0,
                            nav.mission_state is MissionState.COMPLETE)
        self._user_mode_updated = False
        self.user_mode = c.user_mode
        if c.notices:
            self.events += [Event(severity, text) for severity, text in c.take_notices()]
        action = c.action
        if action is Action.DISARM and self.armed:
            self._disarm("Disarmed by failsafe")
        if action is not self._failsafe_action:
            self._failsafe_action = action
            if action > Action.WARN:                # a failsafe begins: its mode starts afresh
                nav.impose(nav_mode, restart=True)
                return nav_mode
        if nav_mode is not nav.mode:
            nav.impose(nav_mode)
        return nav_mode

    def _user_mode_changed(self) -> None:
        self.user_mode = self.navigator.mode
        self._user_mode_updated = True
        if self.user_mode not in _NOT_AFTER_DISARM:
            self._mode_after_disarm = self.user_mode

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

    def _disarmed_afresh(self) -> None:
        """What a simulator restart and a reset both start again: disarmed without an output,
        no failsafe, the user's mode Hold, home not valid until the state source allows it,
        the estimator's announcements."""
        self.armed = False
        self.output = None
        self.commander.reset()
        self._failsafe_action = Action.NONE
        self.user_mode, self._user_mode_updated = FlightMode.HOLD, False
        self._home_valid = False
        self.estimator_events = EstimatorAnnouncer()

    def _simulator_restarted(self) -> None:
        self._disarmed_afresh()
        self.time_us = None
        rally = self.navigator.rally_points
        self.navigator = Navigator(self.navigator.config, self.origin)
        self.navigator.configure_manual(self._manual_config())
        if self.mission_items:
            self.navigator.set_mission(self.mission_items)
        self.navigator.set_rally_points(rally)
        self.events.append(Event(SEVERITY_WARNING, "Simulator restarted (time went backwards): disarmed"))
        self.push_sim_params()

    # -- reset without restart (docs/sitl.md, Reset) ----------------------------------------
    def request_reset(self, pose: ResetPose, restore_params: bool = False) -> str | None:
        """MAV_CMD_SECTORPILOT_RESET: refused while armed; accepted, the pose is queued for
        the simulator (:meth:`take_world_messages`) and :meth:`reset` follows its answer;
        ``restore_params``: the parameters go back to their values at start too. A repeated
        request while one is pending changes nothing (but may add ``restore_params``)."""
        if self.armed:
            return "Reset denied: armed (disarm first)"
        self._reset_params = self._reset_params or restore_params
        if self.reset_pending is None:
            self.reset_pending = pose
            self.world_messages.append(pose)
        return None

    def reset(self) -> list[str]:
        """The simulator has reset the vehicle at :attr:`reset_pending`: every component starts
        afresh, from this one place (controller, sector monitor, navigator with its mission,
        rally points and home, geofence, commander with its failsafe state and injected
        failures, the sector announcements), and, if asked, the parameters take their values
        at start again (defaults and ``--param``; SIM_* ones queue for the simulator). The
        origin and the clock stay: time goes on. Returns the parameters that changed."""
        pose, self.reset_pending = self.reset_pending, None
        if pose is None:
            return []
        changed = self._restore_params() if self._reset_params else []
        self._reset_params = False
        self._disarmed_afresh()
        self._thrust_cmd_N = None
        self._unfinished_dt_s = None
        self._controlled = False
        at_rest = VehicleState(np.array([pose.north_m, pose.east_m, pose.down_m]), np.zeros(3),
                               np.array([0.0, 0.0, pose.yaw_rad]), np.zeros(3))
        self.controller.reset(at_rest)
        self.monitor.reset()
        self._statuses = None
        self._announced_violated = set()
        # the estimate's landing floor and home height go with the flight that set them: the
        # navigator starts again with home on the ground under the origin
        self._ground_down_m = None
        self.navigator.configure(self._navigator_config())
        self.navigator.reset()
        self.mission_items = []
        self.geofence.reset()
        self._mode_after_disarm = FlightMode.HOLD
        self.valid = ALL_VALID
        # the estimate starts again from alignment at the new pose (arming and home wait for it)
        if self._estimator is not None:
            self._estimator.reset()
        self.events.append(Event(SEVERITY_INFO, f"Reset: at rest at north {pose.north_m:g} m, "
                                 f"east {pose.east_m:g} m, yaw {np.degrees(pose.yaw_rad):g} deg"
                                 + (f", {len(changed)} parameters restored" if changed else "")))
        return changed

    def _restore_params(self) -> list[str]:
        """Every parameter back to its value at start; the names that changed (each put in
        force as a PARAM_SET would, :meth:`on_param_change`)."""
        changed = []
        for name, value in self._start_params.items():
            if self.params.get(name) != value:
                self.params.set(name, value)
                changed.append(name)
        for name in changed:
            self.on_param_change(name, self.params.get(name))
        return changed

    def reset_failed(self, result: int) -> None:
        """The simulator refused the reset (MAV_RESULT ``result``): nothing changed."""
        self.reset_pending, self._reset_params = None, False
        self.events.append(Event(SEVERITY_WARNING, f"Reset failed: the simulator answered MAV_RESULT {result}"))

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
    def estimator(self):
        """The estimator (:class:`autopilot.estimation.Estimator`, the EKF2_* parameters),
        stepped by the node while EST_SOURCE is 1; built at first use, so that a vehicle
        flying ground truth does not load numba (about 100 MB, docs/estimation.md §7)."""
        if self._estimator is None:
            from .estimation import Estimator, EstimatorConfig
            self._estimator = Estimator(self.params.build(EstimatorConfig))
        return self._estimator

    @property
    def uses_estimator(self) -> bool:
        """The controller flies the estimate (EST_SOURCE 1), not the simulator's state message."""
        return int(self.params.get("EST_SOURCE")) == STATE_SOURCE_ESTIMATOR

    def estimate_refusal(self) -> str | None:
        """Why the estimate does not allow arming yet (PX4's "Preflight Fail" wording), or None
        (always None flying on ground truth)."""
        if not self.uses_estimator:
            return None
        reason = self.estimator.reason
        return f"Preflight Fail: {reason[0].upper()}{reason[1:]}" if reason else None

    @property
    def home_valid(self) -> bool:
        """Home is set (HOME_POSITION is sent): on ground truth from the first sample, on the
        estimator once its estimate was first ready (PX4 sets home at the first valid global
        position) and then kept, as PX4 keeps it, until the simulator restarts."""
        if not self._home_valid and self.state is not None:
            self._home_valid = not self.uses_estimator or self.estimator.ready
        return self._home_valid

    @property
    def prearm_ok(self) -> bool:
        """The pre-arm checks pass (SYS_STATUS PREARM_CHECK health)."""
        return (self.armable and self.commander.prearm_failure(self.user_mode) is None
                and self.estimate_refusal() is None)

    @property
    def mode(self) -> FlightMode:
        """The mode flown (PX4's nav_state): the user's, or the one a failsafe imposes."""
        return self.navigator.mode

    @property
    def custom_mode(self) -> int:
        return mode_info(self.navigator.mode).custom_mode

    @property
    def standard_mode(self) -> int:
        return mode_info(self.navigator.mode).standard_mode

    @property
    def intended_custom_mode(self) -> int:
        """The user's mode (CURRENT_MODE.intended_custom_mode; differs during a failsafe)."""
        return mode_info(self.user_mode).custom_mode

    @property
    def in_failsafe(self) -> bool:
        """A failsafe acts (Hold, Return, Land, Descend, ...; not a mere warning)."""
        return self.commander.in_failsafe

    @property
    def mavlink_signal_lost(self) -> bool:
        """FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL OFF is injected: the ground-station links are silent."""
        return self.commander.failures.active(UNIT_MAVLINK_SIGNAL) == TYPE_OFF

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
        if self.reset_pending is not None:
            return "Arming denied: reset in progress"
        if not force and not self.armable:
            return "Arming denied: sensors unhealthy (no simulator data)"
        if not force:
            refused = (self.estimate_refusal() or self.commander.prearm_failure(self.user_mode)
                       or self.navigator.arming_refusal((self.time_us or 0) * 1e-6))
            if refused:
                return refused
        if self.state is not None and self.uses_estimator and self.navigator.landed_state not in FLYING:
            self._latch_ground()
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
        """Disarm; the user's mode falls back from Land, Return, Descend or Takeoff to the last
        one before them (PX4's UserModeIntention::onDisarm), so re-arming does not take off."""
        if self.armed:
            self.armed = False
            self._thrust_cmd_N = None
            self.navigator.disarmed()
            self.events.append(Event(SEVERITY_INFO, text))
            if self.user_mode in _NOT_AFTER_DISARM:
                self.user_mode, self._user_mode_updated = self._mode_after_disarm, True

    def _user_command(self, mode: FlightMode, command, *args) -> str | None:
        """A command that changes the user's mode: refused while flight termination is active,
        or, armed, into a mode the state cannot support (PX4); accepted, it is the user's mode
        and takes over from a failsafe where PX4 allows it."""
        if self.commander.terminated:
            return "Mode change denied: flight termination active"
        if self.armed:
            refused = self.commander.mode_refused(mode)
            if refused is not None:
                return refused
        if not self.commander.takeover_allowed():
            return f"Mode change denied: failsafe {self.commander.action.text} active"
        refused = command(*args)
        if refused is None:
            self._user_mode_changed()
        return refused

    def set_mode(self, mode: FlightMode) -> str | None:
        return self._user_command(mode, self.navigator.set_mode, mode)

    def takeoff(self, alt_rel_m: float | None) -> str | None:
        return self._user_command(FlightMode.TAKEOFF, self.navigator.takeoff, alt_rel_m)

    def land(self) -> str | None:
        return self._user_command(FlightMode.LAND, self.navigator.land)

    def return_to_launch(self) -> str | None:
        return self._user_command(FlightMode.RETURN, self.navigator.return_to_launch)

    def reposition(self, north_m: float, east_m: float, down_m: float, yaw_rad: float | None) -> str | None:
        return self._user_command(FlightMode.HOLD, self.navigator.reposition, north_m, east_m, down_m, yaw_rad)

    def set_yaw(self, yaw_rad: float) -> str | None:
        return self.navigator.set_yaw(yaw_rad)

    def set_speed(self, speed_m_s: float) -> str | None:
        return self.navigator.set_speed(speed_m_s)

    def set_home(self, lat_lon_alt: tuple[float, float, float] | None) -> str | None:
        return self.navigator.set_home(*(lat_lon_alt or ()))

    def start_mission(self, first: int | None = None) -> str | None:
        return self._user_command(FlightMode.MISSION, self.navigator.start_mission, first)

    def set_mission_current(self, seq: int) -> str | None:
        return self.navigator.set_current(seq)

    def set_mission(self, items: list[MissionItem]) -> str | None:
        before = self.navigator.mode
        refused = self.navigator.set_mission(items)
        if refused is None:
            self.mission_items = list(items)
            if self.navigator.mode is not before:       # a cleared mission ends MISSION: Hold
                self._user_mode_changed()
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
        COM_RC_IN_MODE takes stick input from MAVLink (1, 2, 3), and while an RC_SIGNAL OFF
        failure is injected (the sticks age into the RC-loss failsafe)."""
        if (int(self.params.get("COM_RC_IN_MODE")) in RC_IN_MODES_WITH_MAVLINK
                and self.commander.failures.active(UNIT_RC_SIGNAL) != TYPE_OFF):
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

    def param_lock(self, name: str, value: float) -> str | None:
        """Why a parameter cannot change now: EST_SOURCE only while disarmed."""
        if name == "EST_SOURCE" and self.armed:
            return "the state source cannot change while armed (disarm first)"
        return None

    def on_param_change(self, name: str, value: float | int) -> None:
        """A parameter was set: every user of the table gets its new values now, so that any
        message handled after the PARAM_VALUE echo sees them (the node is single-threaded and
        runs a control step only between messages, so gains too change at the next step).
        A simulator parameter (SIM_*) queues for the simulator."""
        self.config = self.params.controller_config()
        self.controller.configure(self.config)
        self.monitor.configure(*self.params.monitor_settings())
        self.navigator.configure(self._navigator_config())
        if self.uses_estimator and self._ground_down_m is not None:
            self.navigator.detector.ground_down_m = self._ground_down_m
        self.geofence.configure(self.params.build(GeofenceConfig))
        self.navigator.configure_manual(self._manual_config())
        self.commander.configure(self.params.build(CommanderConfig))
        self.commander.set_gains([self.controller.gains[loop] for loop in Loop])
        if name.startswith(SIM_PREFIX):
            self.world_messages.append((name, self.params.get(name)))
        if name.startswith("EKF2_") and self._estimator is not None:
            from .estimation import EstimatorConfig
            self.estimator.configure(self.params.build(EstimatorConfig))
        if name == "EST_SOURCE":
            self.state_source_changed()

    def state_source_changed(self) -> None:
        """EST_SOURCE changed (disarmed): to the estimator, it starts again from alignment
        (arming waits for it, and home for its first ready estimate)."""
        self._home_valid = False
        self.estimator_events = EstimatorAnnouncer()
        if self.uses_estimator:
            self.estimator.reset()
        self.events.append(Event(SEVERITY_INFO, "State source: " + (
            "estimator" if self.uses_estimator else "ground truth")))

    def push_sim_params(self) -> None:
        """Queue every simulator parameter (the first sensor sample, a simulator restart)."""
        self.world_messages += [(d.name, self.params.get(d.name)) for d in self.params.definitions
                                if d.name.startswith(SIM_PREFIX)]

    # -- the world, the links and the battery -------------------------------------------------
    def inject_failure(self, failure: Failure) -> Verdict:
        """MAV_CMD_INJECT_FAILURE: refused unless SYS_FAILURE_EN, UNSUPPORTED unless the
        simulator (or the autopilot, for the RC and MAVLink signals) models it; accepted,
        it is remembered and, for the simulator's units, queued for it."""
        c = self.commander
        verdict = c.failures.verdict(failure, bool(c.config.failure_injection))
        if verdict is Verdict.ACCEPTED:
            c.failures.apply(failure)
            c.failures_changed()
            if failure.unit not in LOCAL_UNITS:
                self.world_messages.append(failure)
            self.events.append(Event(SEVERITY_INFO, f"Failure injected: {failure.label}"))
        return verdict

    def take_world_messages(self) -> list:
        """What to send the simulator: :class:`~autopilot.commander.Failure` (COMMAND_LONG 420),
        ``(SIM_* name, value)`` (PARAM_SET) and :class:`~mavkit.reset.ResetPose`
        (COMMAND_LONG MAV_CMD_SECTORPILOT_RESET), in order."""
        messages, self.world_messages = self.world_messages, []
        return messages

    def gcs_heartbeat(self) -> None:
        """A HEARTBEAT from a MAV_TYPE_GCS sender arrived (now: the last step's time)."""
        self.commander.gcs_heartbeat((self.time_us or 0) * 1e-6)

    def battery_status(self, time_us: int, reading: BatteryReading) -> None:
        """The simulator's BATTERY_STATUS, in the datagram of the step at ``time_us``."""
        self.commander.battery_status(time_us * 1e-6, reading)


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
