"""The Navigator: flight modes and commands in, one controller setpoint per step out.

Call :meth:`Navigator.step` every control step, armed or not, with the
simulation time and the vehicle state; fly the returned setpoint while
armed. Commands return None when accepted, else a short reason (COMMAND_ACK
DENIED plus STATUSTEXT on the MAVLink side). Events (mode changes, mission
progress, landed state, texts) come out of the next ``step``.

Modes, as PX4 flies them: HOLD holds where the vehicle is, pressed onto the
ground when landed; POSITION, ALTITUDE and STABILIZED fly the sticks
(MANUAL_CONTROL, :mod:`.manual`), entered only with recent sticks;
TAKEOFF climbs vertically at MPC_TKO_SPEED, then HOLDs at the takeoff point;
LAND descends on PX4's landing profile until the land detector says on the
ground; RETURN flies to the destination RTL_TYPE chooses (home, a rally point, the
mission landing; :mod:`.rtl`) and lands there (:meth:`.plans.Planner.return_to`);
MISSION flies the mission; OFFBOARD follows offboard setpoints (position,
velocity, attitude or body rates; their loss is the commander's:
:meth:`Navigator.offboard_fresh`). Two modes only a failsafe enters
(:meth:`Navigator.impose`): DESCEND lands without a horizontal position (level,
at MPC_LAND_SPEED), TERMINATION flies nothing. After a touchdown the vehicle is
disarmed after COM_DISARM_LAND, and if it never took off after COM_DISARM_PRFLT
(``NavOutput.disarm``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mavkit.geo import PX4_SITL_HOME

from ..core import (AltitudeSetpoint, AttitudeSetpoint, PositionRateSetpoint, PositionSetpoint,
                    RateSetpoint, VehicleState, VelocitySetpoint)
from ..state_source import ALL_VALID, Validity
from . import manual as sticks_map
from . import offboard as offboard_frames
from .config import NavigatorConfig
from .events import (SEVERITY_INFO, LandedState, LandedStateChanged, MissionState,
                     ModeChanged, NavEvent, StatusText)
from .land_detector import LandDetector
from .mission_items import MissionItem
from .mission_runner import SET_HOME_HERE, ItemPlanner, MissionRunner
from .manual import ManualConfig, ManualInput, Sticks
from .modes import MANUAL_MODES, FlightMode
from .home import Home
from .offboard import OffboardInput, OffboardSetpoint
from .plan import Plan
from .plans import Planner
from .rally import rally_error
from .rtl import HERE, plan_return
from .tasks import Climb, Descend, Land

SPEED_NO_CHANGE, SPEED_DEFAULT = -1.0, -2.0
"""DO_CHANGE_SPEED param2 values that do not set a speed."""


@dataclass(frozen=True, slots=True)
class NavOutput:
    """One step's result.

    ``speed_limit_m_s`` is the horizontal speed the setpoint rate limiter should fly now:
    MPC_XY_CRUISE or the last DO_CHANGE_SPEED in the auto modes, None in OFFBOARD (the
    controller's own v_max, SP_V_MAX). :func:`.speed.navigator_speed_m_s` turns it into
    the limiter's speed along the line (MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP/DN).
    """

    setpoint: (PositionSetpoint | PositionRateSetpoint | VelocitySetpoint | AltitudeSetpoint
               | AttitudeSetpoint | RateSetpoint)
    disarm: bool
    speed_limit_m_s: float | None
    events: list[NavEvent]


class Navigator:
    """Flight modes and commands in, the controller's setpoint of each step out.

    Owns the mode, the plan being flown (a :class:`~.plan.Plan` of tasks), the mission's
    progress, the offboard input, the land detector and :class:`~.home.Home`. Pure: time
    and state come in with each :meth:`step`; commands answer None (accepted) or why not.
    """

    def __init__(self, config: NavigatorConfig = NavigatorConfig(),
                 origin: tuple[float, float, float] = PX4_SITL_HOME):
        self.config = config
        self.mode = FlightMode.HOLD
        self.home = Home(origin, config.ground_down_m)
        self.planner = Planner(config, self.home)
        self.mission = MissionRunner()
        self.rally_points: list[MissionItem] = []
        self.offboard = OffboardInput()
        self.manual = ManualInput()
        self.manual_config = ManualConfig()
        self.detector = LandDetector(config.ground_down_m, config.land_trigger_s)
        self._items = ItemPlanner(self.planner, self.home)
        self._events: list[NavEvent] = []
        self._t_s = -math.inf
        self._state: VehicleState | None = None
        self._armed = False
        self._plan: Plan | None = None          # the plan being flown; None: build one
        self._target_ned_m = np.zeros(3)
        self._psi_s_rad = 0.0
        self._takeoff_alt_m = config.takeoff_alt_m
        self._reposition: tuple[np.ndarray, float | None] | None = None
        self._speed_m_s: float | None = None
        self._armed_s = 0.0
        self._taken_off = False
        self._touchdown_s: float | None = None
        self._landed_state = LandedState.ON_GROUND
        self._valid = ALL_VALID
        self._descend: Descend | None = None
        self._manual_step_s: float | None = None

    def reset(self) -> None:
        """Everything as at boot (a vehicle reset): Hold, no mission, no rally points, no
        offboard or stick input, home back under the origin, the land detector on the ground.
        The configuration and the origin stay."""
        config, manual_config, origin = self.config, self.manual_config, self.home.origin
        self.__init__(config, origin)
        self.configure_manual(manual_config)

    def configure(self, config: NavigatorConfig) -> None:
        """New constants (a parameter changed), in force for the next command and step."""
        self.config = config
        self.planner.config = config
        self.detector.trigger_time_s = config.land_trigger_s
        self.detector.ground_down_m = config.ground_down_m

    def configure_manual(self, config: ManualConfig) -> None:
        """The manual modes' constants (a parameter changed), in force from the next step."""
        self.manual_config = config

    # -- state -----------------------------------------------------------------------------
    @property
    def landed_state(self) -> LandedState:
        """MAV_LANDED_STATE for EXTENDED_SYS_STATE."""
        return self._landed_state

    @property
    def mission_state(self) -> MissionState:
        return self.mission.state

    @property
    def mission_current(self) -> int:
        return self.mission.current

    @property
    def speed_limit_m_s(self) -> float | None:
        if self.mode is FlightMode.OFFBOARD:
            return None
        return self._speed_m_s if self._speed_m_s is not None else self.config.cruise_speed_m_s

    # -- the control step ------------------------------------------------------------------
    def step(self, t_s: float, state: VehicleState, armed: bool, valid: Validity = ALL_VALID,
             low_thrust: bool | None = None) -> NavOutput:
        """One control step; ``valid`` says which parts of ``state`` can be trusted (the rest
        holds its last valid value). ``low_thrust`` (the collective below hover, given when
        ``state`` is an estimate): the land detector decides on it (:class:`LandDetector`)."""
        self._t_s, self._state, self._valid = t_s, state, valid
        on_ground = self.detector.update(t_s, state, valid.horizontal_velocity, low_thrust)
        if armed != self._armed:
            self._arming_changed(armed, state)
        if armed:
            setpoint = self._control(t_s, state, on_ground)
            self._taken_off |= not on_ground
        else:
            setpoint = PositionSetpoint(np.array(state.zeta_ned_m, dtype=float), float(state.eta_rad[2]))
        disarm = armed and self._auto_disarm(t_s, on_ground)
        self._update_landed_state(armed, on_ground)
        events, self._events = self._events, []
        return NavOutput(setpoint, disarm, self.speed_limit_m_s, events)

    def _control(self, t_s: float, state: VehicleState, on_ground: bool):
        if self.mode is FlightMode.OFFBOARD:
            setpoint = self.offboard.control(t_s, self._psi_s_rad, self.manual_config.collective_max_N)
            if isinstance(setpoint, AttitudeSetpoint):
                self._psi_s_rad = float(setpoint.eta_s_rad[2])
            elif isinstance(setpoint, RateSetpoint):
                self._psi_s_rad = float(state.eta_rad[2])
            else:
                self._psi_s_rad = setpoint.psi_s_rad
            return setpoint
        if self.mode in MANUAL_MODES:
            return self._manual_control(t_s, state, on_ground)
        if self.mode is FlightMode.DESCEND:
            return self._descend_step(state, on_ground)
        if self.mode is FlightMode.TERMINATION:
            return PositionSetpoint(np.array(state.zeta_ned_m, dtype=float), self._psi_s_rad)
        for _ in range(self.mission.total + 4):         # each pass flies, or moves to the next plan
            if self._plan is None:
                self._plan = Plan(self._build(state, on_ground))
            plan = self._plan
            target, yaw, finished = plan.step(t_s, state, on_ground)
            if yaw is not None:
                self._psi_s_rad = yaw
            if target is not None:
                self._target_ned_m = target
            if not finished:
                break
            self._plan_finished(state, on_ground)
            if self._plan is plan:
                break
        return PositionSetpoint(self._target_ned_m, self._psi_s_rad)

    def _manual_control(self, t_s: float, state: VehicleState, on_ground: bool):
        """The sticks' setpoint: the last sticks received while they are fresh (the RC-loss
        failsafe acts on their age), centred once they are not. On the ground Position and
        Altitude stay pressed onto it until the throttle asks to climb; Stabilized flies the
        throttle's thrust from the ground up."""
        c = self.manual_config
        s = self.manual.sticks if self.manual_fresh(t_s) else sticks_map.CENTRED
        dt = 0.0 if self._manual_step_s is None else t_s - self._manual_step_s
        self._manual_step_s = t_s
        psi = float(state.eta_rad[2])
        climb_down = sticks_map.climb_rate_down_m_s(s, c)
        if on_ground and self.mode is not FlightMode.STABILIZED and climb_down >= 0.0:
            self._psi_s_rad = psi
            return PositionSetpoint(self.planner.hold(state, True)[0].target_ned_m, psi)
        self._psi_s_rad = math.remainder(self._psi_s_rad + sticks_map.yaw_rate_rad_s(s, c) * dt, math.tau)
        if self.mode is FlightMode.POSITION:
            return PositionRateSetpoint(sticks_map.position_rate_ned_m_s(s, psi, c), self._psi_s_rad)
        phi, theta = sticks_map.tilt_rad(s, c)
        eta_s = (phi, theta, self._psi_s_rad)
        if self.mode is FlightMode.ALTITUDE:
            return AltitudeSetpoint(climb_down, eta_s)
        return AttitudeSetpoint(eta_s, sticks_map.collective_thrust_N(s, c))

    def _build(self, state: VehicleState, on_ground: bool) -> list:
        """The plan of the current mode, from the state now."""
        p = self.planner
        if self.mode is FlightMode.TAKEOFF:
            return p.climb(state, p.down_at_height(self._takeoff_alt_m))
        if self.mode is FlightMode.LAND:
            return p.land(state)
        if self.mode is FlightMode.RETURN:
            return self._build_return(state, on_ground)
        if self.mode is FlightMode.MISSION:
            return self._build_mission_item(state, on_ground)
        if self._reposition is not None:
            return p.reposition(state, on_ground, *self._reposition)
        return p.hold(state, on_ground)

    def _build_return(self, state: VehicleState, on_ground: bool) -> list:
        """RETURN from here to where RTL_TYPE says, chosen now (as PX4 does on entering it);
        on the ground: stay landed."""
        if on_ground:
            return self.planner.land(state)
        route = plan_return(self.config.rtl_type, state.zeta_ned_m, self.home, self.rally_points,
                            self.mission.items, self.mission.current)
        where = route.kind if route.index is None else f"{route.kind} {route.index}"
        self._say(SEVERITY_INFO, f"Return to {where}" if route.kind != HERE else
                  "Return: no rally point, landing here")
        if route.kind == HERE:
            return self.planner.land(state)
        return self.planner.return_to(state, route)

    def _build_mission_item(self, state: VehicleState, on_ground: bool) -> list:
        plan = self._items.plan(self.mission.items[self.mission.current], state, on_ground)
        if plan.speed_m_s is not None:
            self.set_speed(plan.speed_m_s)
        if plan.home is not None:                     # DO_SET_HOME
            self.set_home(*(() if plan.home == SET_HOME_HERE else plan.home))
        if plan.mode is not None:                     # NAV_RETURN_TO_LAUNCH: RETURN mode flies it
            self._events += self.mission.item_done()
            self._enter(plan.mode)
            return self._build(state, on_ground)
        return plan.tasks

    def _descend_step(self, state: VehicleState, on_ground: bool) -> VelocitySetpoint:
        if self._descend is None:
            self._descend = Descend(self.config.land_speed_m_s, self.config.velocity_tau_s)
        if on_ground and self._landed_state is not LandedState.ON_GROUND:
            self._say(SEVERITY_INFO, "Landing complete" if self._taken_off else "Landed")
        return VelocitySetpoint(self._descend.velocity(state, self._valid.vertical), self._psi_s_rad)

    def _plan_finished(self, state: VehicleState, on_ground: bool) -> None:
        """The last task of the plan completed (once per plan)."""
        if self.mode is FlightMode.TAKEOFF:
            if self._plan.tasks:
                self._hold_at_target()                # at the takeoff point, as PX4
            else:
                self._enter(FlightMode.HOLD)
                self._say(SEVERITY_INFO, "Already higher than the takeoff altitude")
        elif self.mode is FlightMode.MISSION:
            self._mission_item_finished(on_ground)
        elif self.mode in (FlightMode.LAND, FlightMode.RETURN):
            self._say(SEVERITY_INFO, "Landing complete" if self._taken_off else "Landed")

    def _mission_item_finished(self, on_ground: bool) -> None:
        self._events += self.mission.item_done()
        if self.mission.state is not MissionState.COMPLETE:
            self._plan = None
        elif not (self.mission.ended_on_ground or on_ground):
            self._say(SEVERITY_INFO, "Mission finished, holding")
            self._hold_at_target()                    # at the last item, as PX4

    def _hold_at_target(self) -> None:
        """HOLD at the target just reached (not where the vehicle happens to be)."""
        target = self._target_ned_m.copy()
        self._enter(FlightMode.HOLD)
        self._reposition = (target, None)

    # -- arming, failsafes, landed state ---------------------------------------------------
    def disarmed(self) -> None:
        """The vehicle disarmed, between two steps or after :attr:`NavOutput.disarm`: told at
        once, so that arming again before the next step starts afresh (the auto-disarm
        timers, the plan) instead of looking like the same arming."""
        if self._armed:
            self._arming_changed(False, self._state)

    def _arming_changed(self, armed: bool, state: VehicleState) -> None:
        self._armed = armed
        self._plan, self._reposition = None, None
        if armed:
            self._armed_s, self._taken_off, self._touchdown_s = self._t_s, False, None
            self._speed_m_s = None
            self._psi_s_rad = float(state.eta_rad[2])
            self._target_ned_m = np.array(state.zeta_ned_m, dtype=float)
        self._sync_mission()

    def _auto_disarm(self, t_s: float, on_ground: bool) -> bool:
        """COM_DISARM_LAND after a touchdown, COM_DISARM_PRFLT after arming without a takeoff."""
        if not on_ground:
            self._touchdown_s = None
            return False
        if self._touchdown_s is None:
            self._touchdown_s = t_s
        if self._taken_off:
            limit, since, why = self.config.disarm_land_s, self._touchdown_s, "landing"
        else:
            limit, since, why = self.config.disarm_preflight_s, self._armed_s, "no takeoff (preflight)"
        if limit < 0 or t_s - since < limit:
            return False
        self._say(SEVERITY_INFO, f"Auto-disarm after {why}")
        return True

    def _update_landed_state(self, armed: bool, on_ground: bool) -> None:
        task = self._plan.task if armed and self._plan and self.mode is not FlightMode.OFFBOARD else None
        if on_ground:
            landed = LandedState.ON_GROUND
        elif isinstance(task, Climb):
            landed = LandedState.TAKEOFF
        elif isinstance(task, Land) or (armed and self.mode is FlightMode.DESCEND):
            landed = LandedState.LANDING
        else:
            landed = LandedState.IN_AIR
        if landed is not self._landed_state:
            self._landed_state = landed
            self._events.append(LandedStateChanged(landed))

    # -- modes -----------------------------------------------------------------------------
    def _enter(self, mode: FlightMode) -> None:
        """Switch to ``mode`` (a fresh plan from the next step); same mode: nothing."""
        if mode is self.mode:
            return
        self.mode = mode
        self._plan, self._reposition, self._descend = None, None, None
        self._manual_step_s = None
        if mode is FlightMode.OFFBOARD:
            self.offboard.restart()
        self._events.append(ModeChanged(mode))
        self._sync_mission()

    def _sync_mission(self) -> None:
        """The mission runs exactly while armed in MISSION mode."""
        if self.mission.total == 0:
            return
        if self._armed and self.mode is FlightMode.MISSION:
            if self.mission.state is not MissionState.ACTIVE:
                self._events += self.mission.run()
        else:
            self._events += self.mission.pause()

    def _say(self, severity: int, text: str) -> None:
        self._events.append(StatusText(severity, text))

    def _now_s(self) -> float:
        received = self.offboard.received_s
        return self._t_s if received is None else max(self._t_s, received)

    def impose(self, mode: FlightMode, restart: bool = False) -> None:
        """Fly ``mode`` because the commander says so (a failsafe begins or ends): no checks.
        ``restart``: a failsafe begins in the mode already flown, which starts afresh (its
        Hold holds where the vehicle is, not at the target of a reposition)."""
        if restart and mode is self.mode:
            self._plan, self._reposition, self._descend = None, None, None
            return
        self._enter(mode)

    def offboard_fresh(self, t_s: float) -> bool:
        """An offboard setpoint arrived within COM_OF_LOSS_T of ``t_s``."""
        return self.offboard.fresh(t_s, self.config.offboard_loss_s)

    # -- commands --------------------------------------------------------------------------
    def set_mode(self, mode: FlightMode) -> str | None:
        """DO_SET_MODE / SET_MODE / DO_SET_STANDARD_MODE; the current mode again is accepted."""
        if mode is self.mode:
            return None
        if mode is FlightMode.OFFBOARD:
            return self.start_offboard()
        if mode in MANUAL_MODES and not self.manual_fresh(self._t_s):
            return f"Switching to {mode.value} is currently not possible: No manual control input"
        if mode is FlightMode.MISSION:
            return self.start_mission()
        if mode is FlightMode.TAKEOFF:
            return self.takeoff()
        self._enter(mode)
        return None

    def hold(self) -> str | None:
        """HOLD where the vehicle is (any state, also on the ground and during a takeoff)."""
        self._enter(FlightMode.HOLD)
        return None

    def takeoff(self, alt_m: float | None = None) -> str | None:
        """NAV_TAKEOFF to ``alt_m`` above home (None/NaN: MIS_TAKEOFF_ALT).

        Accepted disarmed too, as PX4 does (QGC sends the takeoff, then arms when it is
        accepted): the climb starts when the vehicle is armed.
        """
        alt = self.config.takeoff_alt_m if alt_m is None or math.isnan(alt_m) else float(alt_m)
        if not (math.isfinite(alt) and alt > 0.0):
            return f"Takeoff denied: altitude {alt_m!r} m"
        self._takeoff_alt_m = alt
        if self.mode is FlightMode.TAKEOFF:
            self._plan = None
        self._enter(FlightMode.TAKEOFF)
        return None

    def land(self) -> str | None:
        """LAND here (NAV_LAND, Land mode)."""
        self._enter(FlightMode.LAND)
        return None

    def return_to_launch(self) -> str | None:
        """RETURN to where RTL_TYPE says, land there, disarm (landed: stay)."""
        self._enter(FlightMode.RETURN)
        return None

    def reposition(self, north_m: float, east_m: float, down_m: float,
                   yaw_rad: float | None = None) -> str | None:
        """DO_REPOSITION to a local NED point (NaN: keep the vehicle's) in HOLD, as PX4 reports.

        From the ground (also during a takeoff that has not left it) the vehicle climbs
        vertically to the target altitude first.
        """
        if not self._armed or self._state is None:
            return "Reposition denied: not armed"
        here = self._state.zeta_ned_m
        target = np.array([float(h) if math.isnan(v) else float(v)
                           for v, h in zip((north_m, east_m, down_m), here)])
        yaw = None if yaw_rad is None or math.isnan(yaw_rad) else float(yaw_rad)
        self._enter(FlightMode.HOLD)
        self._reposition, self._plan = (target, yaw), None
        return None

    def set_yaw(self, yaw_rad: float) -> str | None:
        """CONDITION_YAW: face ``yaw_rad`` (absolute, NED) from now on, until a task sets its own."""
        if not self._armed or self.detector.on_ground:
            return "Yaw denied: not flying"
        if self.mode is FlightMode.OFFBOARD:
            return "Yaw denied: offboard controls yaw"
        if not math.isfinite(yaw_rad):
            return "Yaw denied: not finite"
        self._psi_s_rad = math.remainder(float(yaw_rad), math.tau)
        return None

    def set_speed(self, speed_m_s: float) -> str | None:
        """DO_CHANGE_SPEED param2: > 0 sets (capped at MPC_XY_VEL_MAX), -1 keeps, -2 restores
        MPC_XY_CRUISE."""
        if math.isnan(speed_m_s) or speed_m_s == SPEED_NO_CHANGE:
            return None
        if speed_m_s == SPEED_DEFAULT:
            self._speed_m_s = None
        elif speed_m_s > 0.0 and math.isfinite(speed_m_s):
            self._speed_m_s = min(float(speed_m_s), self.config.xy_vel_max_m_s)
        else:
            return f"Speed denied: {speed_m_s!r} m/s"
        return None

    def set_home(self, lat_deg: float | None = None, lon_deg: float | None = None,
                 alt_amsl_m: float | None = None) -> str | None:
        """DO_SET_HOME: the return point and the reference of relative altitudes (None: here).

        The local NED origin stays where it is (``home.origin``).
        """
        if lat_deg is None:
            if self._state is None:
                return "Set home denied: no position"
            self.home.set_ned(self._state.zeta_ned_m)
            return None
        values = (lat_deg, lon_deg, alt_amsl_m)
        if not all(v is not None and math.isfinite(v) for v in values):
            return "Set home denied: position not finite"
        self.home.set_geodetic(float(lat_deg), float(lon_deg), float(alt_amsl_m))
        return None

    # -- missions --------------------------------------------------------------------------
    def set_mission(self, items: list[MissionItem]) -> str | None:
        """A new mission (empty: cleared); flying one, MISSION restarts at its item 0."""
        reason, events = self.mission.set_items(items)
        if reason is not None:
            return reason
        self._events += events
        if self.mode is FlightMode.MISSION:
            if self.mission.total == 0:
                self._enter(FlightMode.HOLD)
            else:
                self._plan = None
                self._sync_mission()
        return None

    def set_rally_points(self, items: list[MissionItem]) -> str | None:
        """New rally points (empty: none), used by the next RETURN."""
        refused = rally_error(items)
        if refused is not None:
            return refused.reason
        self.rally_points = list(items)
        return None

    def set_current(self, seq: int) -> str | None:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT: flying the mission, go there now."""
        running = self._armed and self.mode is FlightMode.MISSION
        reason, events = self.mission.set_current(seq, running)
        self._events += events
        if reason is None and running:
            self._plan = None
        return reason

    def start_mission(self, first: int | None = None) -> str | None:
        """MISSION mode (optionally from item ``first``); resumes at the current item.

        Armed on the ground, the first position item takes off by itself.
        """
        if self.mission.total == 0:
            return "Mission denied: no mission"
        if first is not None:
            reason = self.set_current(first)
            if reason is not None:
                return reason
        self._enter(FlightMode.MISSION)
        return None

    # -- offboard --------------------------------------------------------------------------
    def offboard_setpoint(self, t_s: float, sp: OffboardSetpoint) -> str | None:
        """A SET_POSITION_TARGET_* setpoint at simulation time ``t_s`` (body frames resolved now)."""
        reason = offboard_frames.check(sp)
        if reason is not None:
            return reason
        if sp.frame != offboard_frames.FRAME_LOCAL_NED:
            if self._state is None:
                return "Offboard setpoint denied: no vehicle state for a relative frame"
            sp = offboard_frames.resolve(sp, self._state)
        self.offboard.receive(t_s, sp)
        return None

    # -- sticks -------------------------------------------------------------------------------
    def manual_input(self, t_s: float, sticks: Sticks) -> None:
        """MANUAL_CONTROL's sticks at simulation time ``t_s`` (COM_RC_IN_MODE: the MAVLink
        side passes them only when stick input comes from MAVLink)."""
        self.manual.receive(t_s, sticks)

    def manual_fresh(self, t_s: float) -> bool:
        """Sticks younger than COM_RC_LOSS_T."""
        received = self.manual.received_s
        now = t_s if received is None else max(t_s, received)
        return self.manual.fresh(now, self.manual_config.rc_loss_t_s)

    def arming_refusal(self, t_s: float) -> str | None:
        """Why arming in the current mode is refused (PX4's manual-mode checks), or None."""
        if self.mode not in MANUAL_MODES:
            return None
        if not self.manual_fresh(t_s):
            return "Arming denied: No manual control input"
        return sticks_map.arming_refusal(self.mode is not FlightMode.STABILIZED, self.manual.sticks)

    def start_offboard(self) -> str | None:
        """OFFBOARD mode, only with a setpoint younger than COM_OF_LOSS_T (as PX4)."""
        if not self.offboard.fresh(self._now_s(), self.config.offboard_loss_s):
            return "Offboard denied: no offboard setpoints"
        self._enter(FlightMode.OFFBOARD)
        return None
