"""Where the controller's state comes from, and which parts of it can be trusted.

Two state sources (parameter/option ``state-source``): ``ground-truth`` flies on the
simulator's state message (ODOMETRY: the truth, with the paper's digital effects and
with the fields a failed sensor can no longer observe set to NaN), ``estimator`` on the
estimate built from the simulated sensors (``autopilot.estimation``). Either way each
control step yields an :class:`Estimate`: the :class:`~autopilot.core.VehicleState` the
controller flies (a part that is not valid holds its last valid value) and a
:class:`Validity` the navigator and the failsafes read (PX4's attitude / local velocity
/ local position / altitude validity).
"""

from __future__ import annotations

from dataclasses import dataclass

from .core import VehicleState


@dataclass(frozen=True, slots=True)
class Validity:
    """Which parts of the state can be trusted (PX4: attitude, v_xy_valid, xy_valid, z_valid)."""

    attitude: bool = True               # eta and the body rates
    horizontal_velocity: bool = True    # v_I north, east
    horizontal_position: bool = True    # zeta north, east
    vertical: bool = True               # zeta down and v_I down

    @property
    def all(self) -> bool:
        return self.attitude and self.horizontal_velocity and self.horizontal_position and self.vertical


ALL_VALID = Validity()


@dataclass(frozen=True, slots=True)
class Estimate:
    """One control step's state, as flown, and what of it is valid."""

    state: VehicleState
    valid: Validity = ALL_VALID
