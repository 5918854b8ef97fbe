"""The mission: its items, the current one, its state, and each item's plan.

Progress follows PX4 and what MAVSDK's ``is_mission_finished`` reads: every
item that completes, skipped camera/gimbal items and DO_CHANGE_SPEED
included, gives a :class:`MissionItemReached`; MISSION_CURRENT changes
(seq or mission_state) give a :class:`MissionCurrentChanged`. A mission
runs while the vehicle is armed in MISSION mode (ACTIVE); leaving the mode
pauses it at the current item (PAUSED), and MISSION resumes there. After the
last item the mission is COMPLETE; MISSION again restarts it from item 0.

DO_JUMP as PX4's ``MissionBase::getNonJumpItem``: moving on to a DO_JUMP whose
repetitions done are fewer than its repeat count (param2) counts one and goes to its
target (param1), else goes past it; so the items from the target to the jump are
flown repeat + 1 times. A DO_JUMP is never the current item while the mission runs
(MISSION_CURRENT shows the target while jumping) and is not reported reached. Set
current onto a DO_JUMP while flying follows the jump without counting a repetition;
not flying, the DO_JUMP stays current until the mission runs. The counts start from 0
with every new mission and when the mission completes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mavkit.geo import geodetic_to_ned

from ..core import VehicleState
from .home import Home
from .events import MissionCurrentChanged, MissionFinished, MissionItemReached, MissionState, NavEvent
from .mission_items import (DO_CHANGE_SPEED, DO_JUMP, DO_SET_HOME, FRAME_LOCAL_NED, GLOBAL_FRAMES,
                            MAX_JUMP_ITERATION, NAV_DELAY, NAV_LAND, NAV_LOITER_TIME,
                            NAV_LOITER_TO_ALT, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH, NAV_TAKEOFF,
                            NAV_WAYPOINT, RELATIVE_ALT_FRAMES, MissionItem, jump_target,
                            mission_refusal, validate)
from .modes import FlightMode
from .plans import Planner
from .tasks import HoldAt


@dataclass
class ItemPlan:
    """What one item asks for: tasks to fly, a speed (DO_CHANGE_SPEED), or a mode (RTL)."""

    tasks: list = field(default_factory=list)
    speed_m_s: float | None = None
    mode: FlightMode | None = None
    home: tuple[float, float, float] | str | None = None    # DO_SET_HOME: HERE or (lat, lon, alt)


SET_HOME_HERE = "here"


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
        self.jumps_done: dict[int, int] = {}       # DO_JUMP seq -> repetitions done (PX4's current count)
        self._reported: tuple[int, int, MissionState] | None = None

    @property
    def total(self) -> int:
        return len(self.items)

    def set_items(self, items: list[MissionItem]) -> tuple[str | None, list[NavEvent]]:
        """Replace the mission (empty: clear it); the current item goes back to 0."""
        for i, item in enumerate(items):
            if item.seq != i or validate(item) is not None:
                return f"Mission item {i} rejected", []
        refused = mission_refusal(items)
        if refused is not None:
            return refused.reason, []
        self.items = list(items)
        self.current = 0
        self.jumps_done = {}
        self.state = MissionState.NOT_STARTED if items else MissionState.NO_MISSION
        return None, self._report()

    def set_current(self, seq: int, running: bool) -> tuple[str | None, list[NavEvent]]:
        if not 0 <= seq < self.total:
            return f"Mission item {seq} does not exist ({self.total} items)", []
        if running:
            resolved = self.resolve(seq, count=False)
            if resolved is None:
                return f"Mission item {seq}: its jumps lead past the end of the mission", []
            seq = resolved
        self.current = seq
        if self.state is MissionState.COMPLETE:
            self.state = MissionState.ACTIVE if running else MissionState.PAUSED
        return None, self._report()

    def resolve(self, seq: int, count: bool) -> int | None:
        """The item flown for ``seq``: itself, or where its DO_JUMPs lead (PX4's
        getNonJumpItem); ``count`` counts the repetitions taken. None past the end (or after
        MAX_JUMP_ITERATION jumps in a row)."""
        for _ in range(MAX_JUMP_ITERATION):
            if not 0 <= seq < self.total:
                return None
            item = self.items[seq]
            if item.command != DO_JUMP:
                return seq
            target, repeat = jump_target(item)
            done = self.jumps_done.get(seq, 0)
            if done < repeat:
                if count:
                    self.jumps_done[seq] = done + 1
                seq = target
            else:
                seq += 1
        return None

    def run(self) -> list[NavEvent]:
        """Execution starts or resumes (armed in MISSION mode); a complete mission restarts.
        A DO_JUMP current is followed (without counting a repetition)."""
        if self.state is MissionState.COMPLETE:
            self.current = 0
        resolved = self.resolve(self.current, count=False)
        if resolved is None:
            return self._finish()
        self.current = resolved
        self.state = MissionState.ACTIVE
        return self._report()

    def pause(self) -> list[NavEvent]:
        if self.state is MissionState.ACTIVE:
            self.state = MissionState.PAUSED
        return self._report()

    def item_done(self) -> list[NavEvent]:
        """The current item completed: report it, move on or finish."""
        events: list[NavEvent] = [MissionItemReached(self.current)]
        following = self.resolve(self.current + 1, count=True)
        if following is None:
            return events + self._finish()
        self.current = following
        return events + self._report()

    def _finish(self) -> list[NavEvent]:
        """COMPLETE (the jump counts start again, as PX4 resets them at the end)."""
        self.state = MissionState.COMPLETE
        self.jumps_done = {}
        return [MissionFinished()] + self._report()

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
        if cmd == DO_SET_HOME:
            return ItemPlan(home=self._home_of(item))
        if cmd == NAV_RETURN_TO_LAUNCH:
            return ItemPlan(mode=FlightMode.RETURN)
        if cmd == NAV_DELAY:
            return ItemPlan(self.planner.hold(state, on_ground, item.param1))
        if cmd not in (NAV_WAYPOINT, NAV_LOITER_TIME, NAV_LOITER_UNLIM, NAV_LOITER_TO_ALT, NAV_TAKEOFF,
                       NAV_LAND):
            return ItemPlan()                       # skipped (camera, gimbal, ROI, VTOL): reached at once
        target = self._target(item, state)
        if cmd == NAV_LAND:
            return ItemPlan(self.planner.land(state, target[0], target[1]))
        if cmd == NAV_TAKEOFF:
            return ItemPlan(self._takeoff(item, target, state, on_ground))
        return ItemPlan(self._implicit_takeoff(target, state, on_ground) + self._fly_to(item, target))

    @staticmethod
    def _home_of(item: MissionItem):
        """DO_SET_HOME: param1 1 here; else lat, lon (x, y degE7) and z AMSL if they are a
        position (None: nothing to set)."""
        if item.param1 == 1.0:
            return SET_HOME_HERE
        lat, lon = float(item.x) * 1e-7, float(item.y) * 1e-7
        if (item.x, item.y) == (0, 0) or not (abs(lat) <= 90 and abs(lon) <= 180 and math.isfinite(item.z)):
            return None
        return lat, lon, float(item.z)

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
                  NAV_LOITER_UNLIM: math.inf, NAV_LOITER_TO_ALT: 0.0}[cmd]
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

