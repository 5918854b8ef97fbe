"""Every tunable parameter, declared once. Defaults come from the airframe."""

from __future__ import annotations

import math

from airframes import G_M_S2, Airframe

from mavkit.sim_params import SIM_PARAMS

from .schema import ParamDef

EPS_MIN_DEFAULTS = {"yw": 1e-8, "eta": 1e-8, "vI": 1e-4, "zeta": 1e-4}
"""eps_min per loop, in the squared units of that loop's x, summed over samples."""

SECTOR_WINDOW_S = 10.0
"""Time constant of the windowed (forgetting) sector estimate."""

GCS_ONLY = "gcs_only"
"""Target of the parameters that exist only so that ground stations find them (no effect)."""

_NO_EFFECT = "accepted for ground-station compatibility, no effect"

PARAM_ALIASES = {"MPC_XY_P": "POS_K_ZETA"}
"""PX4 names for a paper parameter: one value, two names (setting either sets both, and
both are echoed; the Corollary 1 gain guard applies to either). The paper has one
position gain k_zeta for all three axes, PX4 a horizontal one (MPC_XY_P) and a vertical
one (MPC_Z_P): MPC_XY_P is k_zeta; MPC_Z_P, which would split the axes, is not declared."""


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
        ParamDef("MPC_XY_P", float, c.k_zeta, 1e-3, 1e2, "1/s", "PX4's position gain: here "
                 "POS_K_ZETA under PX4's name (one value, two names; the paper's k_zeta acts on "
                 "all three axes); guarded by Corollary 1 as POS_K_ZETA", "Gains", "k_zeta"),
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
        ParamDef("EST_SOURCE", int, STATE_SOURCE_GROUND_TRUTH, 0, 1, "", "State source the "
                 "controller flies: 1 the estimator (autopilot/estimation on HIL_SENSOR and "
                 "HIL_GPS, as PX4 SITL flies EKF2; `python -m autopilot` sets 1 unless "
                 "--state-source ground-truth or --flight); 0 the simulator's state message "
                 "(ODOMETRY: ground truth with the digital effects, for verification; the "
                 "default of a Vehicle fed its states directly). Changes only while disarmed "
                 "(armed: PARAM_ERROR PERMISSION_DENIED); PX4 has no such parameter",
                 "State source", "state_source"),
    ) + _px4_compatibility() + _manual_control(airframe) + _estimator() + _failsafes() + _simulator()


STATE_SOURCE_GROUND_TRUTH, STATE_SOURCE_ESTIMATOR = 0, 1
STATE_SOURCES = {"ground-truth": STATE_SOURCE_GROUND_TRUTH, "estimator": STATE_SOURCE_ESTIMATOR}
"""EST_SOURCE's values by their command-line names (``--state-source``)."""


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
                 "waypoint (when its param2 is 0 or NaN)", g, "acceptance_radius_m"),
        ParamDef("MPC_LAND_SPEED", float, 0.7, 0.1, 5.0, "m/s", "Descent speed when landing", g,
                 "land_speed_m_s"),
        ParamDef("MPC_TKO_SPEED", float, 1.5, 0.1, 5.0, "m/s", "Climb speed during takeoff", g,
                 "takeoff_speed_m_s"),
        ParamDef("MPC_XY_CRUISE", float, 5.0, 0.1, 20.0, "m/s", "Horizontal speed in the auto "
                 "modes unless DO_CHANGE_SPEED says otherwise: the rate limiter's speed (not "
                 "SP_V_MAX), capped at MPC_XY_VEL_MAX", g, "cruise_speed_m_s"),
        ParamDef("MPC_XY_VEL_MAX", float, 12.0, 0.1, 20.0, "m/s", "Hard limit of every "
                 "horizontal speed the navigator asks for (MPC_XY_CRUISE, DO_CHANGE_SPEED, "
                 "mission speeds)", g, "xy_vel_max_m_s"),
        ParamDef("MPC_Z_VEL_MAX_UP", float, 3.0, 0.5, 8.0, "m/s", "Climb speed limit in the "
                 "auto modes (the rate limiter's vertical part); the takeoff climbs at the "
                 "lower of it and MPC_TKO_SPEED", g, "z_vel_max_up_m_s"),
        ParamDef("MPC_Z_VEL_MAX_DN", float, 1.5, 0.5, 4.0, "m/s", "Descent speed limit in the "
                 "auto modes (the rate limiter's vertical part); the landing's descent speed "
                 "above MPC_LAND_ALT1", g, "descent_speed_m_s"),
        # Return and geofence, as PX4 (RTL_* read by the navigator, GF_* by the geofence; PX4
        # gives RTL_DESCEND_ALT and RTL_LAND_DELAY no maximum: 10000 stands for none)
        ParamDef("RTL_TYPE", int, 0, 0, 6, "", "Return destination: 0 closest of home and rally "
                 "points; 1 closest of mission landing and rally points (home if neither); 2 "
                 "mission path to the mission landing, else backwards to home; 3 closest of home, "
                 "mission landing and rally points; 4 as 2, whichever end is fewer items away; 5 "
                 "closest rally point (none: land here); 6 as 0 (no flight-time estimate)", g,
                 "rtl_type"),
        ParamDef("RTL_DESCEND_ALT", float, 30.0, 0.0, 10000.0, "m", "Return: after arriving, "
                 "descend to this altitude above the destination (if higher), wait RTL_LAND_DELAY, "
                 "land", g, "rtl_descend_alt_m"),
        ParamDef("RTL_LAND_DELAY", float, 0.0, -1.0, 10000.0, "s", "Return: hover this long at "
                 "RTL_DESCEND_ALT before landing; negative (-1): hover there, do not land", g,
                 "rtl_land_delay_s"),
        ParamDef("GF_ACTION", int, 2, 0, 5, "", "Geofence breach action: 0 none (no check), "
                 "1 warning, 2 hold, 3 return, 4 terminate, 5 land", g, "gf_action"),
        ParamDef("GF_MAX_HOR_DIST", float, 0.0, 0.0, 10000.0, "m", "Geofence: maximum horizontal "
                 "distance from home; 0: no limit", g, "max_hor_dist_m"),
        ParamDef("GF_MAX_VER_DIST", float, 0.0, 0.0, 10000.0, "m", "Geofence: maximum height "
                 "above home; 0: no limit", g, "max_ver_dist_m"),
        # Commander: auto-disarm and offboard loss (also read by the navigator)
        ParamDef("COM_DISARM_LAND", float, 2.0, -1.0, 20.0, "s", "Disarm this long after landing "
                 "is detected; negative: never", g, "disarm_land_s"),
        ParamDef("COM_DISARM_PRFLT", float, 10.0, -1.0, 20.0, "s", "Disarm this long after arming "
                 "if no takeoff follows; negative: never", g, "disarm_preflight_s"),
        ParamDef("COM_OF_LOSS_T", float, 1.0, 0.0, 60.0, "s", "Offboard setpoints older than this "
                 "are lost: the offboard-loss failsafe, COM_OBL_RC_ACT", g, "offboard_loss_s"),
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
        ParamDef("COM_RC_IN_MODE", int, 1, 0, 4, "", "Stick input: 1, 2, 3 MANUAL_CONTROL from any "
                 "ground station (QGC's Radio page is complete with 1); 0 an RC transmitter only and "
                 "4 none: MANUAL_CONTROL is ignored (the simulated vehicle has no RC receiver)", g,
                 "rc_in_mode"),
        # Set by PX4 test scripts before a flight; no matching behaviour here (yet)
        ParamDef("SENS_BAR_AUTOCAL", int, 1, 0, 1, "", "PX4: calibrate the offsets between several "
                 "barometers at boot; this vehicle has one barometer (the estimator estimates its "
                 f"offset); {_NO_EFFECT}", g, GCS_ONLY),
    )


def _manual_control(airframe: Airframe) -> tuple[ParamDef, ...]:
    """PX4's parameters of the manual modes (Position, Altitude, Stabilized: sticks from
    MANUAL_CONTROL, autopilot/navigator/manual.py) and of the RC-loss failsafe, PX4's
    names, units, ranges and defaults; MPC_THR_HOVER defaults to the airframe's hover
    thrust m g / (4 Tmax)."""
    g, p = "Manual control", airframe.physical
    hover = round(p.m_kg * G_M_S2 / (4.0 * p.Tmax_N), 4)
    return (
        ParamDef("MPC_VEL_MANUAL", float, 10.0, 3.0, 20.0, "m/s", "Position mode: horizontal "
                 "velocity at full stick (at most MPC_XY_VEL_MAX)", g,
                 "vel_manual_m_s"),
        ParamDef("MPC_MAN_Y_MAX", float, 150.0, 0.0, 400.0, "deg/s", "Yaw rate at full yaw stick "
                 "in Position, Altitude and Stabilized mode", g, "man_y_max_deg_s"),
        ParamDef("MPC_MAN_TILT_MAX", float, 35.0, 1.0, 70.0, "deg", "Tilt at full roll/pitch stick "
                 "in Altitude and Stabilized mode (sigma_c, TILT_MAX, still clamps)", g,
                 "man_tilt_max_deg"),
        ParamDef("MPC_HOLD_DZ", float, 0.1, 0.0, 1.0, "", "Stick deadzone (fraction of the half "
                 "range) of the velocity and yaw-rate sticks: inside it Position mode holds", g,
                 "hold_dz"),
        ParamDef("MPC_XY_MAN_EXPO", float, 0.6, 0.0, 1.0, "", "Expo of the horizontal velocity "
                 "sticks in Position mode: (1 - e) x + e x^3", g, "xy_man_expo"),
        ParamDef("MPC_Z_MAN_EXPO", float, 0.6, 0.0, 1.0, "", "Expo of the climb-rate stick", g,
                 "z_man_expo"),
        ParamDef("MPC_YAW_EXPO", float, 0.6, 0.0, 1.0, "", "Expo of the yaw-rate stick", g,
                 "yaw_expo"),
        ParamDef("MPC_THR_HOVER", float, hover, 0.1, 0.8, "norm", "Hover thrust (of 4 Tmax): the "
                 "centred throttle stick in Stabilized mode (PX4's MPC_THR_CURVE 0 with this as "
                 "the estimate); the paper's loops compensate gravity with m g", g, "thr_hover"),
        ParamDef("MPC_MANTHR_MIN", float, 0.08, 0.0, 1.0, "norm", "Stabilized mode: collective "
                 "thrust (of 4 Tmax) at the bottom of the throttle stick", g, "manthr_min"),
        ParamDef("COM_RC_LOSS_T", float, 0.5, 0.0, 35.0, "s", "Manual control loss: no "
                 "MANUAL_CONTROL for this long (simulation time); switching into a manual mode "
                 "needs sticks younger than this", g, "rc_loss_t_s"),
        ParamDef("NAV_RCL_ACT", int, 2, 1, 6, "", "Manual control loss action: 1 Hold, 2 Return, "
                 "3 Land, 5 Terminate, 6 Disarm (both stop the motors); 4 (undefined in PX4) none. "
                 "Not if the sticks were lost at arming, until they come back (PX4)", g, "rcl_act"),
        ParamDef("COM_RCL_EXCEPT", int, 0, 0, 15, "", "Modes where manual control loss is ignored "
                 "(bits): 0 Mission, 1 Hold (and Takeoff, Land, Return), 2 Offboard, 3 External "
                 "(no external modes here)", g, "rcl_except"),
    )


def _estimator() -> tuple[ParamDef, ...]:
    """PX4 EKF2's parameters (names, units, defaults and ranges of PX4; docs/estimation.md)."""
    from ..estimation.config import EstimatorConfig

    d, g = EstimatorConfig(), "Estimator (EKF2)"
    return (
        ParamDef("EKF2_GYR_NOISE", float, d.gyr_noise_rad_s, 0.0001, 0.1, "rad/s", "Rate gyro "
                 "noise for covariance prediction", g, "gyr_noise_rad_s"),
        ParamDef("EKF2_ACC_NOISE", float, d.acc_noise_m_s2, 0.01, 1.0, "m/s^2", "Accelerometer "
                 "noise for covariance prediction", g, "acc_noise_m_s2"),
        ParamDef("EKF2_GYR_B_NOISE", float, d.gyr_b_noise_rad_s2, 0.0, 0.01, "rad/s^2", "Process "
                 "noise for IMU rate gyro bias prediction", g, "gyr_b_noise_rad_s2"),
        ParamDef("EKF2_ACC_B_NOISE", float, d.acc_b_noise_m_s3, 0.0, 0.01, "m/s^3", "Process "
                 "noise for IMU accelerometer bias prediction", g, "acc_b_noise_m_s3"),
        ParamDef("EKF2_GPS_P_NOISE", float, d.gps_p_noise_m, 0.01, 10.0, "m", "Measurement noise "
                 "for GNSS position (floor of the reported eph)", g, "gps_p_noise_m"),
        ParamDef("EKF2_GPS_V_NOISE", float, d.gps_v_noise_m_s, 0.01, 5.0, "m/s", "Measurement noise "
                 "for GNSS velocity (floor of the reported speed accuracy)", g, "gps_v_noise_m_s"),
        ParamDef("EKF2_BARO_NOISE", float, d.baro_noise_m, 0.01, 15.0, "m", "Measurement noise for "
                 "barometric altitude", g, "baro_noise_m"),
        ParamDef("EKF2_HEAD_NOISE", float, d.head_noise_rad, 0.01, 1.0, "rad", "Measurement noise "
                 "for magnetic heading fusion", g, "head_noise_rad"),
        ParamDef("EKF2_GPS_P_GATE", float, d.gps_p_gate_sd, 1.0, 10.0, "SD", "Gate size for GNSS "
                 "position fusion", g, "gps_p_gate_sd"),
        ParamDef("EKF2_GPS_V_GATE", float, d.gps_v_gate_sd, 1.0, 10.0, "SD", "Gate size for GNSS "
                 "velocity fusion", g, "gps_v_gate_sd"),
        ParamDef("EKF2_BARO_GATE", float, d.baro_gate_sd, 1.0, 10.0, "SD", "Gate size for "
                 "barometric and GNSS height fusion", g, "baro_gate_sd"),
        ParamDef("EKF2_HDG_GATE", float, d.hdg_gate_sd, 1.0, 10.0, "SD", "Gate size for magnetic "
                 "heading fusion", g, "hdg_gate_sd"),
        ParamDef("EKF2_GPS_DELAY", float, d.gps_delay_ms, 0.0, 300.0, "ms", "GNSS measurement "
                 "delay relative to IMU measurements", g, "gps_delay_ms"),
        ParamDef("EKF2_HGT_REF", int, d.hgt_ref, 0, 1, "", "Height reference: 0 barometer, "
                 "1 GNSS (PX4's 2 range and 3 vision are not modelled)", g, "hgt_ref"),
        ParamDef("EKF2_GPS_CTRL", int, d.gps_ctrl, 0, 7, "", "GNSS aiding bitmask: 1 lon/lat, "
                 "2 altitude, 4 3D velocity", g, "gps_ctrl"),
        ParamDef("EKF2_BARO_CTRL", int, d.baro_ctrl, 0, 1, "", "Barometric height fusion: "
                 "0 disabled, 1 enabled", g, "baro_ctrl"),
        ParamDef("EKF2_NOAID_TOUT", int, d.noaid_tout_us, 500_000, 10_000_000, "us", "Maximum "
                 "inertial dead-reckoning time: then horizontal position is invalid", g,
                 "noaid_tout_us"),
        ParamDef("EKF2_NOAID_NOISE", float, d.noaid_noise_m, 0.5, 50.0, "m", "Measurement noise "
                 "of the fake position fused without aiding", g, "noaid_noise_m"),
        ParamDef("EKF2_REQ_NSATS", int, d.req_nsats, 4, 12, "", "Required satellite count for "
                 "GNSS use", g, "req_nsats"),
        ParamDef("EKF2_REQ_EPH", float, d.req_eph_m, 2.0, 100.0, "m", "Required horizontal "
                 "accuracy (eph) for GNSS use", g, "req_eph_m"),
        ParamDef("EKF2_REQ_EPV", float, d.req_epv_m, 2.0, 100.0, "m", "Required vertical "
                 "accuracy (epv) for GNSS use", g, "req_epv_m"),
        ParamDef("EKF2_REQ_SACC", float, d.req_sacc_m_s, 0.5, 5.0, "m/s", "Required speed "
                 "accuracy for GNSS use", g, "req_sacc_m_s"),
        ParamDef("EKF2_REQ_GPS_H", float, d.req_gps_h_s, 0.1, 30.0, "s", "Required GNSS health "
                 "time: the checks pass this long before GNSS is used", g, "req_gps_h_s"),
        ParamDef("EKF2_MAG_DECL", float, d.mag_decl_deg, -180.0, 180.0, "deg", "Magnetic "
                 "declination used by the heading fusion", g, "mag_decl_deg"),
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
                 "control 0-2 become NAV_RCL_ACT (PX4)",
                 g, "obl_rc_act"),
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
    """PX4 SITL's simulator parameters (``mavkit.sim_params``: names, defaults, ranges shared
    with the simulator, which applies them): declared here so that ground stations set them
    as on PX4; the autopilot pushes them at the first sensor sample and at each change."""
    return tuple(ParamDef(p.name, p.type, p.default, p.min, p.max, p.unit, f"{p.description} "
                          "(applied by the simulator)", "Simulator", "sim_" + p.name[4:].lower())
                 for p in SIM_PARAMS)
