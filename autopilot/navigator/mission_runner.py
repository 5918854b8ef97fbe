"""The mission: its items, the current one, its state, and each item's plan.

Progress follows PX4 and what MAVSDK's ``is_mission_finished`` reads: every
item that completes, skipped camera/gimbal items and DO_CHANGE_SPEED
included, gives a :class:`MissionItemReached`; MISSION_CURRENT changes
(seq or mission_state) give a :class:`MissionCurrentChanged`. A mission
runs while the vehicle is armed in MISSION mode (ACTIVE); leaving the mode
pauses it at the current item (PAUSED), and MISSION resumes there. After the
last item the mission is COMPLETE; MISSION again restarts it from item 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mavkit.geo import geodetic_to_ned

from ..core import VehicleState
from .home import Home
from .events import MissionCurrentChanged, MissionFinished, MissionItemReached, MissionState, NavEvent
from .mission_items import (DO_CHANGE_SPEED, FRAME_LOCAL_NED, GLOBAL_FRAMES, NAV_DELAY, NAV_LAND,
                            NAV_LOITER_TIME, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH, NAV_TAKEOFF,
                            NAV_WAYPOINT, RELATIVE_ALT_FRAMES, MissionItem, validate)
from .modes import FlightMode
from .plans import Planner
from .tasks import HoldAt


@dataclass
class ItemPlan:
    """What one item asks for: tasks to fly, a speed (DO_CHANGE_SPEED), or a mode (RTL)."""

    tasks: list = field(default_factory=list)
    speed_m_s: float | None = None
    mode: FlightMode | None = None


def item_position_ned(item: MissionItem, origin: tuple[float, float, float],
                      home_down_m: float) -> tuple[float, float, float]:
    """Where a mission item is, in local NED from ``origin`` (lat, lon deg, alt m AMSL).

    Global frames carry degE7 in x and y; lat = lon = 0 means "not given" (a NAV_TAKEOFF
    or NAV_LAND at the current position). Relative-altitude frames are above home (at
    down ``home_down_m``), the other global frames AMSL; LOCAL_NED is (north, east, down)
    in metres. What is not given is NaN (FRAME_MISSION: everything).
    """
    if item.frame == FRAME_LOCAL_NED:
        return float(item.x), float(item.y), float(item.z)
    if item.frame not in GLOBAL_FRAMES:
        return math.nan, math.nan, math.nan
    down = home_down_m - item.z if item.frame in RELATIVE_ALT_FRAMES else origin[2] - item.z
    if item.x == 0 and item.y == 0:
        return math.nan, math.nan, float(down)
    north, east, _ = geodetic_to_ned(item.x * 1e-7, item.y * 1e-7, origin[2], origin)
    return north, east, float(down)


def _yaw_deg(value: float) -> float | None:
    return math.radians(value) if math.isfinite(value) else None


class MissionRunner:
    """The uploaded mission and its progress."""

    def __init__(self):
        self.items: list[MissionItem] = []
        self.current = 0
        self.state = MissionState.NO_MISSION
        self._reported: tuple[int, int, MissionState] | None = None

    @property
    def total(self) -> int:
        return len(self.items)

    def set_items(self, items: list[MissionItem]) -> tuple[str | None, list[NavEvent]]:
        """Replace the mission (empty: clear it); the current item goes back to 0."""
        for i, item in enumerate(items):
            if item.seq != i or validate(item) is not None:
                return f"Mission item {i} rejected", []
        self.items = list(items)
        self.current = 0
        self.state = MissionState.NOT_STARTED if items else MissionState.NO_MISSION
        return None, self._report()

    def set_current(self, seq: int, running: bool) -> tuple[str | None, list[NavEvent]]:
        if not 0 <= seq < self.total:
            return f"Mission item {seq} does not exist ({self.total} items)", []
        self.current = seq
        if self.state is MissionState.COMPLETE:
            self.state = MissionState.ACTIVE if running else MissionState.PAUSED
        return None, self._report()

    def run(self) -> list[NavEvent]:
        """Execution starts or resumes (armed in MISSION mode); a complete mission restarts."""
        if self.state is MissionState.COMPLETE:
            self.current = 0
        self.state = MissionState.ACTIVE
        return self._report()

    def pause(self) -> list[NavEvent]:
        if self.state is MissionState.ACTIVE:
            self.state = MissionState.PAUSED
        return self._report()

    def item_done(self) -> list[NavEvent]:
        """The current item completed: report it, move on or finish."""
        events: list[NavEvent] = [MissionItemReached(self.current)]
        if self.current + 1 < self.total:
            self.current += 1
        else:
            self.state = MissionState.COMPLETE
            events.append(MissionFinished())
        return events + self._report()

    @property
    def ended_on_ground(self) -> bool:
        """The last item lands (NAV_LAND) or returns (NAV_RETURN_TO_LAUNCH)."""
        return bool(self.items) and self.items[-1].command in (NAV_LAND, NAV_RETURN_TO_LAUNCH)

    def report(self) -> MissionCurrentChanged:
        return MissionCurrentChanged(self.current, self.total, self.state)

    def _report(self) -> list[NavEvent]:
        now = (self.current, self.total, self.state)
        if now == self._reported:
            return []
        self._reported = now
        return [self.report()]


class ItemPlanner:
    """Turns a mission item into an :class:`ItemPlan` with the vehicle state now."""

    def __init__(self, planner: Planner, home: Home):
        self.planner = planner
        self.home = home

    def plan(self, item: MissionItem, state: VehicleState, on_ground: bool) -> ItemPlan:
        cmd = item.command
        if cmd == DO_CHANGE_SPEED:
            return ItemPlan(speed_m_s=item.param2)
        if cmd == NAV_RETURN_TO_LAUNCH:
            return ItemPlan(mode=FlightMode.RETURN)
        if cmd == NAV_DELAY:
            return ItemPlan(self.planner.hold(state, on_ground, item.param1))
        if cmd not in (NAV_WAYPOINT, NAV_LOITER_TIME, NAV_LOITER_UNLIM, NAV_TAKEOFF, NAV_LAND):
            return ItemPlan()                       # skipped (camera, gimbal, VTOL): reached at once
        target = self._target(item, state)
        if cmd == NAV_LAND:
            return ItemPlan(self.planner.land(state, target[0], target[1]))
        if cmd == NAV_TAKEOFF:
            return ItemPlan(self._takeoff(item, target, state, on_ground))
        return ItemPlan(self._implicit_takeoff(target, state, on_ground) + self._fly_to(item, target))

    def _target(self, item: MissionItem, state: VehicleState) -> list[float]:
        """The item's position, with what it does not give taken from the vehicle's."""
        position = item_position_ned(item, self.home.origin, self.home.down_m)
        return [float(here) if math.isnan(p) else p for p, here in zip(position, state.zeta_ned_m)]

    def _fly_to(self, item: MissionItem, target: list[float]) -> list:
        cmd = item.command
        yaw = _yaw_deg(item.param4) if cmd in (NAV_WAYPOINT, NAV_LOITER_UNLIM) else None
        radius = item.param2 if cmd == NAV_WAYPOINT else None
        tasks = [self.planner.goto(target, radius, yaw)]
        hold_s = {NAV_WAYPOINT: item.param1, NAV_LOITER_TIME: item.param1,
                  NAV_LOITER_UNLIM: math.inf}[cmd]
        if hold_s > 0:
            tasks.append(HoldAt(target, hold_s))
        return tasks

    def _takeoff(self, item: MissionItem, target: list[float], state: VehicleState,
                 on_ground: bool) -> list:
        """Climb vertically to the item's altitude (from the ground at least the takeoff
        altitude, as PX4), then fly to its position (done at once when it gives none);
        already higher, it is a waypoint."""
        if on_ground:
            target[2] = min(target[2], self._takeoff_down_m())
        goto = self.planner.goto(target, yaw_rad=_yaw_deg(item.param4))
        return self.planner.climb(state, target[2]) + [goto]

    def _implicit_takeoff(self, target: list[float], state: VehicleState, on_ground: bool) -> list:
        """On the ground, a position item takes off first to its altitude, at least the
        takeoff altitude (PX4's implicit mission takeoff)."""
        if not on_ground:
            return []
        return self.planner.climb(state, min(target[2], self._takeoff_down_m()))

    def _takeoff_down_m(self) -> float:
        return self.planner.down_at_height(self.planner.config.takeoff_alt_m)

