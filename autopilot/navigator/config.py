"""The navigator's constants, named after the PX4 parameters they stand for.

Field names match the ``target`` of the PX4-compatibility parameters in
``autopilot.params.definitions`` where one exists, so a config can be built
with ``NavigatorConfig(**{f: store.by_target(f) for f in PARAM_FIELDS})``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class NavigatorConfig:
    takeoff_alt_m: float = 2.5              # MIS_TAKEOFF_ALT, above home
    rtl_return_alt_m: float = 30.0          # RTL_RETURN_ALT, above the return destination
    rtl_descend_alt_m: float = 30.0         # RTL_DESCEND_ALT, above the return destination
    rtl_land_delay_s: float = 0.0           # RTL_LAND_DELAY; negative: hover, never land
    rtl_type: int = 0                       # RTL_TYPE (see rtl.py)
    acceptance_radius_m: float = 2.0        # NAV_ACC_RAD, horizontal
    alt_acceptance_radius_m: float = 0.8    # NAV_MC_ALT_RAD, vertical
    land_speed_m_s: float = 0.7             # MPC_LAND_SPEED, below land_alt2_m
    descent_speed_m_s: float = 1.5          # MPC_Z_VEL_MAX_DN: descent limit, landing above land_alt1_m
    z_vel_max_up_m_s: float = 3.0           # MPC_Z_VEL_MAX_UP: climb limit
    land_alt1_m: float = 10.0               # MPC_LAND_ALT1: start slowing down
    land_alt2_m: float = 5.0                # MPC_LAND_ALT2: land_speed from here down
    takeoff_speed_m_s: float = 1.5          # MPC_TKO_SPEED
    cruise_speed_m_s: float = 5.0           # MPC_XY_CRUISE, until DO_CHANGE_SPEED
    xy_vel_max_m_s: float = 12.0            # MPC_XY_VEL_MAX: cap on every horizontal speed
    disarm_land_s: float = 2.0              # COM_DISARM_LAND; negative: never
    disarm_preflight_s: float = 10.0        # COM_DISARM_PRFLT; negative: never
    offboard_loss_s: float = 1.0            # COM_OF_LOSS_T
    land_trigger_s: float = 1.0             # LNDMC_TRIG_TIME
    ground_down_m: float = 0.0              # the ground under the home position (flat)
    velocity_tau_s: float = 1.0             # m / k_vI: a velocity error e accelerates by e / tau (Descend)


PARAM_FIELDS = ("takeoff_alt_m", "rtl_return_alt_m", "rtl_descend_alt_m", "rtl_land_delay_s",
                "rtl_type", "acceptance_radius_m", "land_speed_m_s",
                "takeoff_speed_m_s", "cruise_speed_m_s", "xy_vel_max_m_s", "descent_speed_m_s",
                "z_vel_max_up_m_s", "disarm_land_s",
                "disarm_preflight_s", "offboard_loss_s")
"""The fields that have a parameter in ``autopilot.params`` today (by target name)."""
