"""Every tunable parameter, declared once. Defaults come from the airframe."""

from __future__ import annotations

import math

from airframes import Airframe

from .schema import ParamDef

EPS_MIN_DEFAULTS = {"yw": 1e-8, "eta": 1e-8, "vI": 1e-4, "zeta": 1e-4}
"""eps_min per loop, in the squared units of that loop's x, summed over samples."""

SECTOR_WINDOW_S = 10.0
"""Time constant of the windowed (forgetting) sector estimate."""

GCS_ONLY = "gcs_only"
"""Target of the parameters that exist only so that ground stations find them (no effect)."""

_NO_EFFECT = "accepted for ground-station compatibility, no effect"


def param_definitions(airframe: Airframe) -> tuple[ParamDef, ...]:
    """The parameter table for this airframe (defaults from its file)."""
    c, p = airframe.control, airframe.physical
    return (
        # Table II gains
        ParamDef("ATT_K_YW", float, c.k_yw, 1e-3, 1e4, "1/s", "k_yw: angular momentum loop gain, "
                 "Gamma_c = k_yw (k_eta e_eta - y_w)", "Gains", "k_yw"),
        ParamDef("ATT_K_ETA", float, c.k_eta, 1e-5, 1e2, "N.m.s/rad", "k_eta: attitude loop gain",
                 "Gains", "k_eta"),
        ParamDef("POS_K_VI", float, c.k_vI, 1e-3, 1e3, "N.s/m", "k_vI: inertial velocity loop gain, "
                 "f_Ic = k_vI e_v - m g e_D", "Gains", "k_vI"),
        ParamDef("POS_K_ZETA", float, c.k_zeta, 1e-3, 1e2, "1/s", "k_zeta: position loop gain, "
                 "v_d = k_zeta e_zeta", "Gains", "k_zeta"),
        # Setpoint conditioning, lead compensator, sigma_c
        ParamDef("SP_V_MAX", float, c.v_max_m_s, 0.05, 20.0, "m/s", "Setpoint rate limiter: maximum "
                 "speed of the position setpoint along the line to the target", "Conditioning",
                 "v_max_m_s"),
        ParamDef("SP_W_F", float, c.w_f_rad_s, 0.05, 100.0, "rad/s", "Natural frequency of the "
                 "critically damped position setpoint filter", "Conditioning", "w_f_rad_s"),
        ParamDef("SP_W_F_YAW", float, c.w_f_rad_s, 0.05, 100.0, "rad/s", "Natural frequency of the "
                 "critically damped yaw setpoint filter", "Conditioning", "w_f_yaw_rad_s"),
        ParamDef("LEAD_T", float, c.lead_T_s, 1e-4, round(0.999 * p.tau_s, 6), "s", "Lead compensator "
                 "(tau s + 1)/(T s + 1): pole time constant T, below the rotor lag tau",
                 "Conditioning", "lead_T_s"),
        ParamDef("LEAD_EN", int, 1, 0, 1, "", "1: lead compensator on; 0: bypassed (for a plant "
                 "without rotor lag)", "Conditioning", "lead_enabled"),
        ParamDef("TILT_MAX", float, c.tilt_max_rad, 0.05, round(math.pi / 2 - 0.01, 6), "rad",
                 "sigma_c: limit on the roll and pitch setpoints", "Conditioning", "tilt_max_rad"),
        # Sector-stability monitor
        ParamDef("SEC_EPS_YW", float, EPS_MIN_DEFAULTS["yw"], 1e-15, 1e6, "(N.m)^2",
                 "eps_min of the angular momentum loop: a is reported once ||x_T||^2 exceeds it",
                 "Monitor", "eps_yw"),
        ParamDef("SEC_EPS_ETA", float, EPS_MIN_DEFAULTS["eta"], 1e-15, 1e6, "(N.m.s)^2",
                 "eps_min of the attitude loop", "Monitor", "eps_eta"),
        ParamDef("SEC_EPS_VI", float, EPS_MIN_DEFAULTS["vI"], 1e-15, 1e6, "N^2",
                 "eps_min of the inertial velocity loop", "Monitor", "eps_vI"),
        ParamDef("SEC_EPS_ZETA", float, EPS_MIN_DEFAULTS["zeta"], 1e-15, 1e6, "(m/s)^2",
                 "eps_min of the position loop", "Monitor", "eps_zeta"),
        ParamDef("SEC_WINDOW", float, SECTOR_WINDOW_S, 0.1, 3600.0, "s", "Time constant of the "
                 "windowed sector estimate (exponential forgetting); the verdict uses the paper's "
                 "cumulative estimate", "Monitor", "window_s"),
        ParamDef("SEC_RATE_HZ", float, 5.0, 0.0, 50.0, "Hz", "Rate of SECTOR_STABILITY_STATUS (one "
                 "per loop) and its NAMED_VALUE_FLOAT mirror, in simulation time; 0 stops them",
                 "Telemetry", "sector_rate_hz"),
        ParamDef("SEC_GAIN_GUARD", int, 1, 0, 1, "", "1: a gain change that the measured sector "
                 "coefficient says would violate Corollary 1 is refused; 0: gains are set unchecked",
                 "Monitor", "gain_guard"),
    ) + _px4_compatibility() + _failsafes() + _simulator()


def _px4_compatibility() -> tuple[ParamDef, ...]:
    """PX4 names that MAVSDK and QGroundControl read or set (same units and defaults as PX4)."""
    g = "PX4 compatibility"
    return (
        # Navigation: read by the navigator through ParamStore.by_target
        ParamDef("MIS_TAKEOFF_ALT", float, 2.5, 0.5, 100.0, "m", "Takeoff altitude above home when "
                 "NAV_TAKEOFF gives none (MAVSDK set_takeoff_altitude)", g, "takeoff_alt_m"),
        ParamDef("RTL_RETURN_ALT", float, 30.0, 0.0, 150.0, "m", "Return altitude above home: climb "
                 "to it before flying home", g, "rtl_return_alt_m"),
        ParamDef("NAV_ACC_RAD", float, 2.0, 0.05, 200.0, "m", "Default acceptance radius of a "
                 "waypoint (when its param2 is 0)", g, "acceptance_radius_m"),
        ParamDef("MPC_LAND_SPEED", float, 0.7, 0.1, 5.0, "m/s", "Descent speed when landing", g,
                 "land_speed_m_s"),
        ParamDef("MPC_TKO_SPEED", float, 1.5, 0.1, 5.0, "m/s", "Climb speed during takeoff", g,
                 "takeoff_speed_m_s"),
        ParamDef("MPC_XY_CRUISE", float, 5.0, 0.1, 20.0, "m/s", "Horizontal speed between "
                 "waypoints unless DO_CHANGE_SPEED says otherwise", g, "cruise_speed_m_s"),
        ParamDef("MPC_XY_VEL_MAX", float, 12.0, 0.1, 20.0, "m/s", "Upper limit of any requested "
                 "horizontal speed (QGC offers change-speed when it exists)", g, "xy_vel_max_m_s"),
        # Commander: auto-disarm and offboard loss (also read by the navigator)
        ParamDef("COM_DISARM_LAND", float, 2.0, -1.0, 20.0, "s", "Disarm this long after landing "
                 "is detected; negative: never", g, "disarm_land_s"),
        ParamDef("COM_DISARM_PRFLT", float, 10.0, -1.0, 20.0, "s", "Disarm this long after arming "
                 "if no takeoff follows; negative: never", g, "disarm_preflight_s"),
        ParamDef("COM_OF_LOSS_T", float, 1.0, 0.0, 60.0, "s", "Offboard setpoints older than this "
                 "are lost: switch to Hold", g, "offboard_loss_s"),
        # Setup-page shim (gcs-expectations 5.9): QGC's PX4 pages look these up
        ParamDef("SYS_AUTOSTART", int, 4001, 1, 999_999, "", "Airframe id (4001: PX4 generic "
                 f"quadrotor); {_NO_EFFECT}", g, GCS_ONLY),
        ParamDef("SYS_AUTOCONFIG", int, 0, 0, 2, "", f"Reset-to-airframe-defaults request; {_NO_EFFECT}",
                 g, GCS_ONLY),
        ParamDef("SYS_HAS_MAG", int, 0, 0, 1, "", "0: no magnetometer (QGC then does not require "
                 f"CAL_MAG0_ID); {_NO_EFFECT}", g, GCS_ONLY),
        ParamDef("CAL_GYRO0_ID", int, 1, 0, 2**31 - 1, "", "Gyroscope device id, non-zero: "
                 f"calibrated; {_NO_EFFECT}", g, GCS_ONLY),
        ParamDef("CAL_ACC0_ID", int, 1, 0, 2**31 - 1, "", "Accelerometer device id, non-zero: "
                 f"calibrated; {_NO_EFFECT}", g, GCS_ONLY),
        ParamDef("COM_RC_IN_MODE", int, 1, 0, 4, "", "Manual control input: 1 MAVLink (QGC's Radio "
                 "page is then complete; the RC-loss failsafe watches MANUAL_CONTROL), 4 none (no "
                 "RC-loss failsafe); 0, 2, 3 as 1", g, "rc_in_mode"),
    )


def _failsafes() -> tuple[ParamDef, ...]:
    """PX4's failsafe parameters (commander_params.yaml, battery_params.c), PX4's defaults,
    and the sector-stability failsafe. The commander reads them (autopilot/commander)."""
    g = "Failsafes"
    link = "0 disabled, 1 Hold, 2 Return, 3 Land, 5 Terminate, 6 Disarm"
    return (
        ParamDef("COM_DL_LOSS_T", int, 10, 5, 300, "s", "GCS connection loss: no HEARTBEAT from a "
                 "MAV_TYPE_GCS sender for this long (simulation time), counted once one was seen",
                 g, "dl_loss_t_s"),
        ParamDef("NAV_DLL_ACT", int, 0, 0, 6, "", f"GCS connection loss action: {link} (in the "
                 "air too: PX4's lockdown)", g, "dll_act", (0, 1, 2, 3, 5, 6)),
        ParamDef("COM_DLL_EXCEPT", int, 0, 0, 31, "", "Modes where GCS connection loss is ignored "
                 "(bits): 0 Mission, 1 auto modes (Hold, Takeoff, Land, Return, Descend), 2 Offboard",
                 g, "dll_except"),
        ParamDef("COM_OBL_RC_ACT", int, 0, 0, 7, "", "Offboard loss action: 0 Position, 1 Altitude, "
                 "2 Stabilized, 3 Return, 4 Land, 5 Hold, 6 Terminate, 7 Disarm; without manual "
                 "control 0-2 become NAV_RCL_ACT (PX4), and Altitude/Stabilized are not flown here",
                 g, "obl_rc_act"),
        ParamDef("COM_RC_LOSS_T", float, 0.5, 0.0, 35.0, "s", "Manual control loss: no manual "
                 "control input for this long", g, "rc_loss_t_s"),
        ParamDef("NAV_RCL_ACT", int, 2, 1, 7, "", "Manual control loss action: 1 Hold, 2 Return, "
                 "3 Land, 5 Terminate, 6 Disarm, 7 Hold without failsafe; not if lost at arming "
                 "until regained (PX4)", g, "rcl_act", (1, 2, 3, 5, 6, 7)),
        ParamDef("COM_RCL_EXCEPT", int, 0, 0, 31, "", "Modes where manual control loss is ignored "
                 "(bits as COM_DLL_EXCEPT)", g, "rcl_except"),
        ParamDef("BAT_LOW_THR", float, 0.15, 0.12, 0.5, "norm", "Battery low below this state of "
                 "charge: warning", g, "bat_low_thr"),
        ParamDef("BAT_CRIT_THR", float, 0.07, 0.05, 0.5, "norm", "Battery critical below this: "
                 "COM_LOW_BAT_ACT; arming refused", g, "bat_crit_thr"),
        ParamDef("BAT_EMERGEN_THR", float, 0.05, 0.03, 0.5, "norm", "Battery emergency below this: "
                 "COM_LOW_BAT_ACT", g, "bat_emergen_thr"),
        ParamDef("COM_LOW_BAT_ACT", int, 0, 0, 3, "", "Battery failsafe: 0 warning, 2 Land at "
                 "critical, 3 Return at critical and Land at emergency (1, deprecated: Return)", g,
                 "low_bat_act"),
        ParamDef("COM_FAIL_ACT_T", float, 5.0, 0.0, 25.0, "s", "Hold this long before a failsafe's "
                 "Return/Land/Descend (a mode change takes over meanwhile); 0: act at once", g,
                 "fail_act_t_s"),
        ParamDef("COM_SPOOLUP_TIME", float, 1.0, 0.0, 30.0, "s", "Battery unhealthy this soon after "
                 "arming disarms (later it warns); the navigator does not wait for it", g,
                 "spoolup_time_s"),
        ParamDef("GF_ACTION", int, 2, 0, 5, "", "Geofence breach action: 0 none, 1 warning, 2 Hold, "
                 "3 Return, 4 Terminate, 5 Land", g, "gf_action"),
        ParamDef("COM_POS_FS_DELAY", int, 1, 1, 100, "s", "Position (or altitude) invalid this long "
                 "before the modes that need it stop: Hold/Mission/Return fall back to Land, then "
                 "Descend (PX4's GPS loss)", g, "pos_fs_delay_s"),
        ParamDef("SEC_FS_ACT", int, 0, 0, 3, "", "Sector-stability failsafe: a loop violating "
                 "Corollary 1 on its windowed coefficient for SEC_FS_T: 0 off, 1 warning, 2 Hold, "
                 "3 Land", g, "sec_fs_act"),
        ParamDef("SEC_FS_T", float, 5.0, 0.0, 60.0, "s", "How long a loop must be violated "
                 "(windowed coefficient) before SEC_FS_ACT (STARMAC's position loop stays violated "
                 "up to ~2 s after a takeoff while flying well)", g, "sec_fs_t_s"),
        ParamDef("SYS_FAILURE_EN", int, 0, 0, 1, "", "1: MAV_CMD_INJECT_FAILURE is accepted "
                 "(forwarded to the simulator); 0: refused (DENIED)", g, "failure_injection"),
    )


SIM_PREFIX = "SIM_"
"""The simulator's parameters: pushed to it on the HIL link (docs/hil-link.md)."""


def _simulator() -> tuple[ParamDef, ...]:
    """PX4 SITL's simulator parameters, applied by the simulator: the autopilot pushes them at
    the first sensor sample and at each change."""
    g = "Simulator"
    return (
        ParamDef("SIM_BAT_DRAIN", float, 60.0, 1.0, 86400.0, "s", "Simulated battery: time for a "
                 "full drain (at hover thrust; it drains with the thrust produced)", g,
                 "sim_bat_drain_s"),
        ParamDef("SIM_BAT_MIN_PCT", float, 50.0, 0.0, 100.0, "%", "Simulated battery: it drains no "
                 "lower than this (PX4 SITL's 50 %: no battery failsafe by default)", g,
                 "sim_bat_min_pct"),
        ParamDef("SIM_GPS_USED", int, 10, 0, 50, "", "Simulated GPS: satellites used", g,
                 "sim_gps_used"),
    )
