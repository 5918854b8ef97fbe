"""The estimator's constants: PX4 EKF2 parameters (names, units and defaults of PX4) and
the fixed values PX4 keeps in code."""

from __future__ import annotations

from dataclasses import dataclass, fields

HGT_REF_BARO = 0
HGT_REF_GNSS = 1
GPS_CTRL_POS = 1        # EKF2_GPS_CTRL bit 0: lon/lat
GPS_CTRL_ALT = 2        # bit 1: altitude
GPS_CTRL_VEL = 4        # bit 2: 3D velocity


@dataclass(frozen=True)
class EstimatorConfig:
    """One field per EKF2 parameter (``autopilot/params/definitions.py`` declares them);
    the comment gives the PX4 name. Defaults are PX4's (``docs/estimation.md``)."""

    gyr_noise_rad_s: float = 0.015          # EKF2_GYR_NOISE
    acc_noise_m_s2: float = 0.35            # EKF2_ACC_NOISE
    gyr_b_noise_rad_s2: float = 0.001       # EKF2_GYR_B_NOISE
    acc_b_noise_m_s3: float = 0.003         # EKF2_ACC_B_NOISE
    gps_p_noise_m: float = 0.5              # EKF2_GPS_P_NOISE
    gps_v_noise_m_s: float = 0.3            # EKF2_GPS_V_NOISE
    baro_noise_m: float = 3.5               # EKF2_BARO_NOISE
    head_noise_rad: float = 0.3             # EKF2_HEAD_NOISE
    gps_p_gate_sd: float = 5.0              # EKF2_GPS_P_GATE
    gps_v_gate_sd: float = 5.0              # EKF2_GPS_V_GATE
    baro_gate_sd: float = 5.0               # EKF2_BARO_GATE
    hdg_gate_sd: float = 2.6                # EKF2_HDG_GATE
    gps_delay_ms: float = 110.0             # EKF2_GPS_DELAY
    hgt_ref: int = HGT_REF_GNSS             # EKF2_HGT_REF: 0 barometer, 1 GNSS
    gps_ctrl: int = GPS_CTRL_POS | GPS_CTRL_ALT | GPS_CTRL_VEL   # EKF2_GPS_CTRL
    baro_ctrl: int = 1                      # EKF2_BARO_CTRL
    noaid_tout_us: int = 5_000_000          # EKF2_NOAID_TOUT
    noaid_noise_m: float = 10.0             # EKF2_NOAID_NOISE
    req_nsats: int = 6                      # EKF2_REQ_NSATS
    req_eph_m: float = 3.0                  # EKF2_REQ_EPH
    req_epv_m: float = 5.0                  # EKF2_REQ_EPV
    req_sacc_m_s: float = 0.5               # EKF2_REQ_SACC
    req_gps_h_s: float = 10.0               # EKF2_REQ_GPS_H
    mag_decl_deg: float = 0.0               # EKF2_MAG_DECL

    @classmethod
    def field_names(cls) -> frozenset[str]:
        return frozenset(f.name for f in fields(cls))


@dataclass(frozen=True)
class EstimatorConstants:
    """Values PX4 keeps in code rather than in parameters (``EKF/common.h``), and this
    estimator's own choices; ``docs/estimation.md`` says which is which."""

    baro_bias_nsd_m_s: float = 0.13         # PX4 baro_bias_nsd: baro offset random walk, m/s/sqrt(Hz)
    reset_timeout_s: float = 7.0            # PX4 reset_timeout_max: GNSS rejected this long -> reset to it
    hgt_fusion_timeout_s: float = 5.0       # PX4 hgt_fusion_timeout_max: height rejected -> reset
    initial_tilt_err_rad: float = 0.1       # PX4 initial_tilt_err
    tilt_align_rad: float = 0.0523599       # 3 deg: tilt aligned once its sigma is below this
    switch_on_gyro_bias_rad_s: float = 0.1  # PX4 switch_on_gyro_bias: initial gyro bias sigma
    switch_on_accel_bias_m_s2: float = 0.2  # PX4 switch_on_accel_bias: initial accel bias sigma
    initial_velocity_m_s: float = 0.5       # initial velocity sigma (at rest)
    align_s: float = 1.0                    # IMU averaged this long for the initial tilt and heading
    at_rest_noise_m: float = 0.5            # constant-position sigma before GNSS aiding (at rest)
    gyro_bias_limit_rad_s: float = 0.4      # bias estimates are clipped to these
    accel_bias_limit_m_s2: float = 2.0
    imu_timeout_s: float = 0.1              # no IMU sample this long: attitude invalid
    imu_stuck_s: float = 0.1                # gyro (accel) bit-identical this long while the other moves
    accel_clip_m_s2: float = 150.0          # |specific force| beyond this on an axis: clipping (16 g parts)
    gyro_clip_rad_s: float = 34.0           # |rate| beyond this on an axis: clipping (2000 deg/s parts)
    clip_hold_s: float = 1.0                # clipping counts this long: ACCEL_ERROR, attitude invalid
    baro_timeout_s: float = 0.5             # no sample this long: the sensor's data timed out
    mag_timeout_s: float = 0.5
    gps_timeout_s: float = 1.0              # 2 x PX4's GNSS_MAX_INTERVAL
    dead_reckon_s: float = 1.0              # no horizontal aiding fused this long: dead reckoning
    history_length: int = 64                # past states kept for delayed fusion (0.64 s at 100 Hz)
