"""Is the vehicle on the ground? A position-and-velocity land detector.

PX4's multicopter land detector also looks at the thrust; the paper's
controller keeps about hover thrust on the ground, so this one decides from
the state alone: *on the ground* once the vehicle has been within
``GROUND_TOLERANCE_M`` of the ground, not moving vertically (and hardly
horizontally), for ``trigger_time_s`` (PX4's LNDMC_TRIG_TIME, 1 s); *in the
air* as soon as it is more than ``AIRBORNE_HEIGHT_M`` above the ground.
"""

from __future__ import annotations

import math

from ..core import VehicleState

GROUND_TOLERANCE_M = 0.05
"""Height above the ground still counted as touching it."""

AIRBORNE_HEIGHT_M = 0.10
"""Height above the ground that counts as having left it (hysteresis over the tolerance)."""

V_DOWN_MAX_M_S = 0.2
V_XY_MAX_M_S = 0.5

ESTIMATED_GROUND_TOLERANCE_M = 2.0
"""On an estimate (``low_thrust`` given): the height above the ground reference below which
low thrust and no vertical motion count as ground contact (PX4's land detector does not
trust the absolute height either; its LNDMC_ALT_MAX is the same kind of bound)."""


class LandDetector:
    """Tracks ground contact; ``update`` once per control step with the simulation time."""

    def __init__(self, ground_down_m: float = 0.0, trigger_time_s: float = 1.0,
                 on_ground: bool = True):
        self.ground_down_m = ground_down_m
        self.trigger_time_s = trigger_time_s
        self.on_ground = on_ground
        self._still_since_s: float | None = None

    def height_m(self, state: VehicleState) -> float:
        """Height above the ground (positive up)."""
        return self.ground_down_m - float(state.zeta_ned_m[2])

    def update(self, t_s: float, state: VehicleState, horizontal_valid: bool = True,
                low_thrust: bool | None = None) -> bool:
        """The verdict after this sample: True on the ground. Without a valid horizontal
        velocity (a lost GPS), the vertical state alone decides. ``low_thrust`` (flying an
        estimate, whose height wanders with the receiver's): touching down is decided by
        the collective thrust below hover with no vertical motion, within
        :data:`ESTIMATED_GROUND_TOLERANCE_M` of the ground, as PX4's land detector does; and
        on the ground, the height counts as a takeoff only with the collective not low."""
        height = self.height_m(state)
        if self.on_ground:
            # on an estimate, its height wandering up with the collective still low (the
            # landing pushing down, or idle) is not a takeoff (PX4 leaves landed on thrust)
            if height > AIRBORNE_HEIGHT_M and not low_thrust:
                self.on_ground = False
                self._still_since_s = None
            return self.on_ground
        if low_thrust is not None:
            resting = (low_thrust and height <= ESTIMATED_GROUND_TOLERANCE_M
                       and self._resting(-math.inf, state, horizontal_valid))
        else:
            resting = self._resting(height, state, horizontal_valid)
        if not resting:
            self._still_since_s = None
        elif self._still_since_s is None:
            self._still_since_s = t_s
        elif t_s - self._still_since_s >= self.trigger_time_s:
            self.on_ground = True
        return self.on_ground

    def hold_on_ground(self, state: VehicleState) -> None:
        """On the ground (disarmed, flying an estimate): the ground is where the estimate
        says the vehicle stands now, so that neither its wander nor its offset is taken for a
        takeoff (PX4 reports landed while disarmed)."""
        self.ground_down_m = float(state.zeta_ned_m[2])
        self.on_ground, self._still_since_s = True, None

    @staticmethod
    def _resting(height_m: float, state: VehicleState, horizontal_valid: bool = True) -> bool:
        v = state.v_I_ned_m_s
        return (height_m <= GROUND_TOLERANCE_M and abs(float(v[2])) <= V_DOWN_MAX_M_S
                and (not horizontal_valid or math.hypot(float(v[0]), float(v[1])) <= V_XY_MAX_M_S))
