"""Where RETURN goes, and by which path: PX4's RTL_TYPE (``RTL::findRtlDestination``).

Chosen when RETURN starts, from the position then:

* 0 (default): the closest of home and the rally points, direct.
* 1: the closest of the mission landing and the rally points, direct; home only if there is
  neither.
* 2: the mission path to the mission landing if the mission has one, else the mission path
  backwards and then home. No rally points.
* 3: the closest of home, the mission landing and the rally points, direct.
* 4: as 2, but the mission landing only if fewer mission items lie ahead of the vehicle on
  the way to it than behind it, else backwards to home.
* 5: the closest rally point, direct; with none, land where the vehicle is.
* 6: PX4 returns home if its estimate of the time to get there fits the battery, else to the
  closest rally point, and, without a time estimate, to the closest of home and the rally
  points. This vehicle has no such estimate: 6 flies as 0.

As in PX4, rally points within 10 m of home are not considered (except with 5), and a
candidate replaces the current choice only if it is more than 2 m closer (horizontal
distances). The mission landing is the first NAV_LAND item with a position; the mission
path is its position items (others skipped) from the current one on (forward), or from the
one before the current one back to the first (backwards). Pure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .home import Home
from .mission_items import NAV_LAND, MissionItem
from .mission_runner import item_position_ned

HOME, RALLY, MISSION_LANDING, HERE = "home", "rally point", "mission landing", "here"
SAFE_POINT_MIN_FROM_HOME_M = 10.0     # PX4's MAX_DIST_FROM_HOME_FOR_LAND_APPROACHES
MIN_DIST_THRESHOLD_M = 2.0            # PX4's MIN_DIST_THRESHOLD


@dataclass(frozen=True)
class Return:
    """A return: fly through ``via`` (mission path points, each at its own altitude), then to
    ``destination`` (NED, m; its down is the destination's altitude) of ``kind``."""

    kind: str
    destination_ned_m: np.ndarray
    via_ned_m: list[np.ndarray] = field(default_factory=list)
    index: int | None = None            # the rally point's or the landing item's seq

    @property
    def lands_directly(self) -> bool:
        """A mission landing is flown as its NAV_LAND (no RTL_DESCEND_ALT, no RTL_LAND_DELAY)."""
        return self.kind == MISSION_LANDING


def _horizontal_m(a, b) -> float:
    return math.hypot(float(a[0] - b[0]), float(a[1] - b[1]))


def _positions(items: Sequence[MissionItem], home: Home) -> list[np.ndarray | None]:
    """Each item's position (None without a horizontal one)."""
    out = []
    for item in items:
        p = np.array(item_position_ned(item, home.origin, home.down_m))
        out.append(None if math.isnan(p[0]) or math.isnan(p[1]) else p)
    return out


def mission_landing(items: Sequence[MissionItem], home: Home) -> int | None:
    """The seq of the mission landing (the first NAV_LAND with a position), or None."""
    for seq, (item, p) in enumerate(zip(items, _positions(items, home))):
        if item.command == NAV_LAND and p is not None:
            return seq
    return None


def plan_return(rtl_type: int, position_ned_m, home: Home, rally: Sequence[MissionItem] = (),
                mission: Sequence[MissionItem] = (), current: int = 0) -> Return:
    """The return RTL_TYPE asks for from ``position_ned_m``, with these rally points and this
    mission (``current``: its current item)."""
    landing = mission_landing(mission, home)
    if rtl_type in (2, 4):
        return _mission_path(rtl_type, mission, current, landing, home, position_ned_m)
    best = Return(HOME, home.ned_m.copy())
    if rtl_type == 5:
        best, min_dist = Return(HERE, np.array(position_ned_m, dtype=float)), math.inf
    elif rtl_type == 1:
        min_dist = math.inf
    else:
        min_dist = _horizontal_m(position_ned_m, home.ned_m)
    if rtl_type in (1, 3) and landing is not None:
        p = _positions(mission, home)[landing]
        d = _horizontal_m(position_ned_m, p)
        if d + MIN_DIST_THRESHOLD_M < min_dist:
            best, min_dist = Return(MISSION_LANDING, p, index=landing), d
    for seq, p in enumerate(_positions(rally, home)):
        if rtl_type != 5 and _horizontal_m(p, home.ned_m) <= SAFE_POINT_MIN_FROM_HOME_M:
            continue
        d = _horizontal_m(position_ned_m, p)
        if d + MIN_DIST_THRESHOLD_M < min_dist:
            best, min_dist = Return(RALLY, p, index=seq), d
    return best


def _mission_path(rtl_type: int, mission: Sequence[MissionItem], current: int, landing: int | None,
                  home: Home, position_ned_m) -> Return:
    """RTL_TYPE 2 and 4: along the mission to its landing, or backwards along it to home."""
    positions = _positions(mission, home)
    forward = landing is not None and (rtl_type == 2 or landing - current < current)
    if forward:
        seqs = range(min(current, landing), landing)
    else:
        seqs = range(min(current, len(mission)) - 1, -1, -1)
    via, down = [], float(position_ned_m[2])
    for seq in seqs:
        p = positions[seq]
        if p is None:
            continue
        down = down if math.isnan(p[2]) else float(p[2])
        via.append(np.array([p[0], p[1], down]))
    if forward:
        return Return(MISSION_LANDING, positions[landing], via, index=landing)
    return Return(HOME, home.ned_m.copy(), via)
