"""What the estimator reports: ESTIMATOR_STATUS flags, per-sensor health, the estimate."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


class EstimatorFlags(enum.IntFlag):
    """MAVLink ESTIMATOR_STATUS_FLAGS, set as PX4's ``get_ekf_soln_status`` (recent form)."""

    ATTITUDE = 1                # attitude valid
    VELOCITY_HORIZ = 2          # horizontal position (and so velocity) valid
    VELOCITY_VERT = 4           # vertical velocity or position valid
    POS_HORIZ_REL = 8           # local horizontal position valid
    POS_HORIZ_ABS = 16          # global horizontal position valid (a GNSS origin)
    POS_VERT_ABS = 32           # vertical aiding active
    POS_VERT_AGL = 64           # terrain estimate valid (never: no range sensor)
    CONST_POS_MODE = 128        # constant (at rest) or fake position fused
    PRED_POS_HORIZ_REL = 256    # horizontal aiding active
    PRED_POS_HORIZ_ABS = 512    # GNSS position fused
    GPS_GLITCH = 1024           # a GNSS velocity or position test ratio > 1
    ACCEL_ERROR = 2048          # accelerometer clipping or stuck


class GpsFix(NamedTuple):
    """One GNSS solution as the estimator reads it (``sim.sensors.GpsReading`` has these
    fields too). Position and velocity in the estimator's local NED frame."""

    position_ned_m: tuple[float, float, float]
    velocity_ned_m_s: tuple[float, float, float]
    fix_type: int = 3
    satellites_used: int = 10
    eph_m: float = 1.0
    epv_m: float = 1.0
    speed_accuracy_m_s: float = float("nan")


@dataclass(frozen=True)
class SensorHealth:
    """One aiding source (or the IMU): data, gating and fusion, as of ``EstimatorStatus.time_s``.

    ``innovation`` and ``innovation_variance`` are per axis (GPS: velocity N, E, D then
    position N, E, D); ``test_ratio`` is ``sqrt(innov^2 / (gate^2 S))`` of the worst
    axis of the latest sample (NaN when none), the form ESTIMATOR_STATUS carries.
    """

    present: bool               # data arriving (not timed out)
    fused: bool                 # the latest sample passed its gate and was fused
    rejected: bool              # the latest sample failed its gate
    timed_out: bool             # no accepted fusion (or, for the IMU, no data) for its timeout
    stuck: bool                 # IMU only: gyro or accel bit-identical while the other moves
    last_sample_s: float        # NaN: never
    last_fused_s: float
    innovation: tuple[float, ...]
    innovation_variance: tuple[float, ...]
    test_ratio: float
    reason: str                 # why it is not fused, '' when it is

    @property
    def healthy(self) -> bool:
        """What SYS_STATUS's health bit says: data present, not stuck, not rejected."""
        return self.present and not self.stuck and not self.rejected and not self.timed_out


@dataclass(frozen=True)
class EstimatorStatus:
    """The full estimate at ``time_s``: state, validity, covariance, innovations, health."""

    time_s: float
    quaternion_wxyz: tuple[float, float, float, float]
    eta_rad: tuple[float, float, float]                 # 3-2-1 roll, pitch, yaw
    zeta_ned_m: tuple[float, float, float]
    v_I_ned_m_s: tuple[float, float, float]
    w_frd_rad_s: tuple[float, float, float]             # gyro - bias
    gyro_bias_rad_s: tuple[float, float, float]
    accel_bias_m_s2: tuple[float, float, float]
    baro_offset_m: float                                # baro altitude - height above origin
    covariance: np.ndarray                              # 16 x 16 error covariance (a copy)
    flags: EstimatorFlags
    attitude_valid: bool
    velocity_horiz_valid: bool
    pos_horiz_valid: bool
    vertical_valid: bool
    dead_reckoning: bool
    tilt_align: bool
    yaw_align: bool
    gps_fusion: bool                                    # GNSS aiding active
    ready: bool
    reason: str                                         # why not ready, '' when ready
    vel_test_ratio: float                               # sqrt test ratios, ESTIMATOR_STATUS
    pos_horiz_test_ratio: float
    pos_vert_test_ratio: float
    mag_test_ratio: float
    pos_horiz_accuracy_m: float                         # sqrt(P_N + P_E)
    pos_vert_accuracy_m: float                          # sqrt(P_D)
    reset_counter: int                                  # ODOMETRY reset_counter
    health: dict[str, SensorHealth]                     # "imu", "gps", "baro", "mag"

    @property
    def attitude_sigma_rad(self) -> tuple[float, float, float]:
        d = np.sqrt(np.diag(self.covariance)[0:3])
        return tuple(float(v) for v in d)
