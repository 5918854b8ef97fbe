"""The estimator: an error-state EKF driven by the IMU, aided by GNSS position and
velocity, barometric height and magnetic heading (``docs/estimation.md``).

Per control step the caller hands in the step's samples with their time, in this
order: :meth:`Estimator.predict` (gyro and accelerometer), then whichever of
:meth:`~Estimator.fuse_baro`, :meth:`~Estimator.fuse_mag`, :meth:`~Estimator.fuse_gps`
have a new sample; :meth:`~Estimator.step` does all of it in one call and returns the
controller's :class:`autopilot.core.VehicleState`. Nothing here reads a clock.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.messages import VehicleState
from ..state_source import VALIDITY, Validity
from . import kernel as k
from .config import (GPS_CTRL_ALT, GPS_CTRL_POS, GPS_CTRL_VEL, HGT_REF_BARO, HGT_REF_GNSS,
                     EstimatorConfig, EstimatorConstants)
from .status import EstimatorStatus, EstimatorFlags, SensorHealth

__all__ = ["Estimator"]

_NAN = math.nan
_GPS_FIX_3D = 3
_HIST_COLUMN = (k.H_V, k.H_V + 1, k.H_V + 2, k.H_P, k.H_P + 1, k.H_P + 2)
"""The history column of each GNSS axis: velocity N, E, D, position N, E, D."""


def _age(t: float, last: float) -> float:
    """Seconds since ``last`` (infinite if never)."""
    return math.inf if last != last else t - last


def _euler(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
    """3-2-1 Euler angles (roll, pitch, yaw) of a unit quaternion, body FRD -> NED."""
    return (math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy)),
            math.asin(min(1.0, max(-1.0, 2.0 * (qw * qy - qx * qz)))),
            math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)))


def _quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def _float3(v) -> tuple[float, float, float]:
    a, b, c = v
    return float(a), float(b), float(c)


class _Source:
    """The running record of one aiding source (or the IMU)."""

    def __init__(self, n_axes: int):
        self.n_axes = n_axes
        self.last_sample_s = self.last_fused_s = self.rejected_since_s = _NAN
        self.fused = self.rejected = False
        self.innovation = self.innovation_variance = (_NAN,) * n_axes
        self.test_ratio = _NAN          # the worst axis, innov^2 / (gate^2 S)
        self.reason = "no data"

    def record(self, t_s: float, fused: bool, innovation, variance, test_ratio: float,
               reason: str = "", rejected: bool | None = None) -> None:
        """The latest sample: ``fused`` if (some of) it was fused, ``rejected`` (default:
        not fused) if (some of) it failed its gate; ``reason`` says why it was not fused."""
        rejected = not fused if rejected is None else rejected
        self.fused, self.rejected = fused, rejected
        self.innovation, self.innovation_variance = tuple(innovation), tuple(variance)
        self.test_ratio = test_ratio
        if fused:
            self.last_fused_s = t_s
        if not rejected:
            self.rejected_since_s = _NAN
        elif self.rejected_since_s != self.rejected_since_s:
            self.rejected_since_s = t_s
        self.reason = reason or (f"innovation test ratio {math.sqrt(test_ratio):.2f} > 1"
                                 if rejected else "")

    def health(self, t_s: float, data_timeout_s: float, fusion_timeout_s: float,
               stuck: bool = False) -> SensorHealth:
        present = _age(t_s, self.last_sample_s) <= data_timeout_s
        ratio = self.test_ratio if present else _NAN
        return SensorHealth(
            present=present, fused=self.fused and present, rejected=self.rejected and present,
            timed_out=_age(t_s, self.last_fused_s) > fusion_timeout_s, stuck=stuck,
            last_sample_s=self.last_sample_s, last_fused_s=self.last_fused_s,
            innovation=self.innovation, innovation_variance=self.innovation_variance,
            test_ratio=math.sqrt(ratio) if ratio == ratio else _NAN,
            reason=self.reason if present else "no data")


class Estimator:
    """Error-state (multiplicative) EKF: 17 nominal states, 16 error states.

    Parameters
    ----------
    config : EstimatorConfig
        The EKF2 parameters (``ParamStore.build(EstimatorConfig)``).
    constants : EstimatorConstants
        What PX4 keeps in code.
    initial_height_m : float
        Height of the vehicle above the NED origin when the estimator starts: the
        vertical origin of the barometric height reference (EKF2_HGT_REF = 0); the
        vehicle boots on the ground at home, so 0.
    """

    def __init__(self, config: EstimatorConfig = EstimatorConfig(),
                 constants: EstimatorConstants = EstimatorConstants(),
                 initial_height_m: float = 0.0):
        self.constants = constants
        self.initial_height_m = float(initial_height_m)
        self.config = config
        self.reset()
        self.configure(config)

    # ---- set-up ----------------------------------------------------------------------

    def configure(self, config: EstimatorConfig) -> None:
        """New parameters, in force from the next sample (PX4 needs a reboot for
        EKF2_HGT_REF; here the height reference switches at once)."""
        if config.hgt_ref not in (HGT_REF_BARO, HGT_REF_GNSS):
            raise ValueError(f"EKF2_HGT_REF must be {HGT_REF_BARO} (baro) or {HGT_REF_GNSS} "
                             f"(GNSS), got {config.hgt_ref!r}")
        self.config = config
        c = self.constants
        offset_nsd = c.baro_bias_nsd_m_s if config.hgt_ref == HGT_REF_GNSS else 0.0
        self._noise = np.array([config.gyr_noise_rad_s, config.acc_noise_m_s2,
                                config.gyr_b_noise_rad_s2, config.acc_b_noise_m_s3, offset_nsd])
        self._gps_delay_s = config.gps_delay_ms * 1e-3
        self._noaid_s = config.noaid_tout_us * 1e-6
        self._declination_rad = math.radians(config.mag_decl_deg)
        if config.hgt_ref == HGT_REF_BARO:
            self._uncorrelate(k.E_BB, 1, 0.0)      # the baro offset is the reference: frozen

    def reset(self) -> None:
        """Back to before alignment."""
        c = self.constants
        self.x = np.zeros(k.N_X)
        self.x[0] = 1.0
        self.P = np.zeros((k.N_E, k.N_E))
        self._F = np.eye(k.N_E)
        self._T = np.zeros((k.N_E, k.N_E))
        self._hist = np.zeros((c.history_length, k.N_H))
        self._hist[:, k.H_T] = -math.inf
        self._k = 0
        self._unit = np.eye(k.N_E)
        self._H_baro = np.zeros(k.N_E)
        self._H_baro[k.E_P + 2], self._H_baro[k.E_BB] = -1.0, 1.0
        self._H_heading = np.zeros(k.N_E)
        self.t_s = _NAN
        self.initialised = self.tilt_align = self.yaw_align = False
        self.gps_fusion = False
        self._gps_origin = False            # GNSS aiding has started once
        self._baro_offset_set = False
        self._align_t0 = _NAN
        self._align_n = 0
        self._align_accel = [0.0, 0.0, 0.0]
        self._align_mag = [0.0, 0.0, 0.0]
        self._align_mag_n = 0
        self._gyro = (0.0, 0.0, 0.0)
        self._gyro_prev = self._accel_prev = None
        self._gyro_changed_s = self._accel_changed_s = _NAN
        self._gyro_sample_s = self._accel_sample_s = _NAN
        self._accel_clip_s = self._gyro_clip_s = _NAN
        self._gps_checks_since = _NAN
        self._gps_check_reason = "no GPS data"
        self._gps_ratios = [_NAN] * 6
        self._gps_fused_s = {"vel": _NAN, "pos": _NAN, "hgt": _NAN}
        self._last_horizontal_aiding_s = self._last_height_fused_s = _NAN
        self._fake_position = None          # (N, E) of constant/fake position fusion
        self._fake_noise_m = c.at_rest_noise_m
        self._const_pos = False
        self.reset_counter = 0
        self._imu = _Source(6)
        self._gps = _Source(6)
        self._baro = _Source(1)
        self._mag = _Source(1)

    # ---- inputs ----------------------------------------------------------------------

    def step(self, t_s: float, gyro_frd_rad_s, accel_frd_m_s2, mag_frd_gauss=None,
             baro_alt_m: float | None = None, gps=None) -> VehicleState:
        """One control step: the IMU sample (None when the sensor gave none), then each
        aiding sample that is new at ``t_s``; returns :meth:`vehicle_state`."""
        if gyro_frd_rad_s is not None and accel_frd_m_s2 is not None:
            self.predict(t_s, gyro_frd_rad_s, accel_frd_m_s2)     # sets both sample times
        elif gyro_frd_rad_s is not None:
            self._gyro_sample_s = t_s
        elif accel_frd_m_s2 is not None:
            self._accel_sample_s = t_s
        if baro_alt_m is not None:
            self.fuse_baro(t_s, baro_alt_m)
        if mag_frd_gauss is not None:
            self.fuse_mag(t_s, mag_frd_gauss)
        if gps is not None:
            self.fuse_gps(t_s, gps)
        return self.vehicle_state()

    def predict(self, t_s: float, gyro_frd_rad_s, accel_frd_m_s2) -> None:
        """Propagate with one IMU sample taken at ``t_s`` (the step since the previous
        sample is the time difference; a sample not later than the previous is ignored)."""
        c = self.constants
        gx, gy, gz = gyro_frd_rad_s
        ax, ay, az = accel_frd_m_s2
        g = gx, gy, gz = float(gx), float(gy), float(gz)
        a = ax, ay, az = float(ax), float(ay), float(az)
        self._gyro_sample_s = self._accel_sample_s = t_s
        if g != self._gyro_prev:
            self._gyro_prev, self._gyro_changed_s = g, t_s
        if a != self._accel_prev:
            self._accel_prev, self._accel_changed_s = a, t_s
        if max(abs(ax), abs(ay), abs(az)) > c.accel_clip_m_s2:
            self._accel_clip_s = t_s
        if max(abs(gx), abs(gy), abs(gz)) > c.gyro_clip_rad_s:
            self._gyro_clip_s = t_s
        self._imu.last_sample_s = t_s
        self._gyro = g
        dt = t_s - self.t_s
        if not dt > 0.0:                    # first sample (NaN), repeated or out of order
            if self.t_s != self.t_s:
                self.t_s = t_s
            return
        self.t_s = t_s
        if not self.initialised:
            self._accumulate_alignment(t_s, a)
            return
        k.predict(self.x, self.P, self._F, self._T, gx, gy, gz, ax, ay, az, dt, self._noise, self._hist,
                  self._k, t_s)
        self._k = (self._k + 1) % c.history_length
        self._after_predict(t_s)

    def fuse_baro(self, t_s: float, altitude_m: float) -> None:
        """Barometric altitude (m, any fixed datum: the offset state absorbs it)."""
        b = self._baro
        b.last_sample_s = t_s
        if not self.config.baro_ctrl:
            b.reason = "EKF2_BARO_CTRL = 0"
            return
        if not self.initialised:
            b.reason = "not aligned"
            return
        x, c = self.x, self.constants
        if not self._baro_offset_set:       # the offset makes the first sample agree
            x[k.X_BB] = altitude_m + x[k.X_P + 2]
            self.P[k.E_BB, k.E_BB] = (self.config.baro_noise_m ** 2
                                      if self.config.hgt_ref == HGT_REF_GNSS else 0.0)
            self._baro_offset_set = True
        innov = altitude_m - (x[k.X_BB] - x[k.X_P + 2])
        S, ratio = self._fuse(self._H_baro, innov, self.config.baro_noise_m ** 2,
                              self.config.baro_gate_sd)
        b.record(t_s, ratio <= 1.0, (innov,), (S,), ratio)
        if ratio <= 1.0:
            self._last_height_fused_s = t_s
        elif _age(t_s, b.rejected_since_s) > c.hgt_fusion_timeout_s:
            self._reset_baro(altitude_m)

    def fuse_mag(self, t_s: float, field_frd_gauss) -> None:
        """Magnetometer (body FRD, any unit): fused as a heading (EKF2_HEAD_NOISE,
        EKF2_HDG_GATE) with the declination EKF2_MAG_DECL."""
        m = self._mag
        m.last_sample_s = t_s
        mx, my, mz = _float3(field_frd_gauss)
        if not self.initialised:
            self._align_mag = [s + v for s, v in zip(self._align_mag, (mx, my, mz))]
            self._align_mag_n += 1
            m.reason = "not aligned"
            return
        if not self.yaw_align:
            self._reset_yaw(mx, my, mz)
            return
        innov, horizontal = k.heading_innovation(self.x, mx, my, mz, self._declination_rad,
                                                 self._H_heading)
        if not horizontal > 0.0:
            m.record(t_s, False, (_NAN,), (_NAN,), _NAN, "no horizontal field")
            return
        S, ratio = self._fuse(self._H_heading, innov, self.config.head_noise_rad ** 2,
                              self.config.hdg_gate_sd)
        m.record(t_s, ratio <= 1.0, (innov,), (S,), ratio)

    def fuse_gps(self, t_s: float, fix) -> None:
        """One GNSS solution delivered at ``t_s``; it describes ``t_s - EKF2_GPS_DELAY``
        and is fused against the state stored then. ``fix`` has the fields of
        :class:`autopilot.estimation.GpsFix` (position and velocity in local NED)."""
        gps, cfg = self._gps, self.config
        gps.last_sample_s = t_s
        reason = self._gps_checks(fix)
        if reason:                          # PX4 stops GNSS fusion while its checks fail
            self._gps_checks_since, self._gps_check_reason = _NAN, reason
            self.gps_fusion = False
            gps.record(t_s, False, gps.innovation, gps.innovation_variance, _NAN, reason,
                       rejected=False)
            return
        if self._gps_checks_since != self._gps_checks_since:
            self._gps_checks_since = t_s
        self._gps_check_reason = ""
        if not (self.initialised and self.tilt_align and self.yaw_align):
            gps.reason = "attitude not aligned"
            return
        passed_s = t_s - self._gps_checks_since
        if not self.gps_fusion:
            if passed_s < cfg.req_gps_h_s:
                gps.reason = (f"GPS checks passing for {passed_s:.1f} of {cfg.req_gps_h_s:g} s "
                              "(EKF2_REQ_GPS_H)")
                return
            self.gps_fusion = True
            if self._gps_origin and self._xy_valid(t_s):
                self._fuse_gps(t_s, fix)    # back within EKF2_NOAID_TOUT: fuse as usual
            else:
                self._reset_to_gps(t_s, fix)
                self._gps_origin = True
            return
        self._fuse_gps(t_s, fix)

    # ---- outputs ---------------------------------------------------------------------

    def vehicle_state(self) -> VehicleState:
        """What the controller flies on: position, velocity, 3-2-1 Euler angles and the
        bias-corrected body rates (views of one new array)."""
        gx, gy, gz = self._gyro
        out = k.outputs(self.x, gx, gy, gz)
        # positional: zeta_ned_m, v_I_ned_m_s, eta_rad, w_frd_rad_s
        return VehicleState(out[0:3], out[3:6], out[6:9], out[9:12])

    def validity(self) -> Validity:
        """Which parts of :meth:`vehicle_state` can be trusted now (PX4's attitude, v_xy,
        xy and z validity: section 3 of ``docs/estimation.md``)."""
        t = self.t_s
        xy = self._xy_valid(t)
        return VALIDITY[self._attitude_valid(t), xy, xy, self._z_valid(t)]

    @property
    def ready(self) -> bool:
        """Aligned and aided: arming may proceed (:attr:`reason` says why not)."""
        return not self.reason

    @property
    def reason(self) -> str:
        """Why the estimate is not ready for flight; '' when it is."""
        t = self.t_s
        if not self.initialised:
            return "estimator: aligning (waiting for IMU data)" if t != t else "estimator: aligning"
        if not self.tilt_align:
            return "estimator: tilt not aligned"
        if self._imu_stuck(t):
            return "estimator: IMU stuck"
        if not self._attitude_valid(t):
            return f"estimator: attitude not valid ({self._imu_health(t).reason or 'IMU'})"
        if self._accel_clipping(t):
            return "estimator: accelerometer clipping"
        if not self.yaw_align:
            return "estimator: heading not aligned (no magnetometer data)"
        if not self.gps_fusion:
            return f"estimator: GPS not fused: {self._gps_check_reason or self._gps.reason}"
        if not self._xy_valid(t):
            return "estimator: horizontal position not valid"
        if not self._z_valid(t):
            return "estimator: height not valid"
        return ""

    def status(self) -> EstimatorStatus:
        """Everything the estimator knows now, ESTIMATOR_STATUS and more (built on demand,
        about 30 us: for telemetry, logs and tests)."""
        t, c, x = self.t_s, self.constants, self.x.tolist()
        P = self.P.copy()
        g = self._gyro
        attitude, xy, z = self._attitude_valid(t), self._xy_valid(t), self._z_valid(t)
        health = {
            "imu": self._imu_health(t),
            "gps": self._gps.health(t, c.gps_timeout_s, c.reset_timeout_s),
            "baro": self._baro.health(t, c.baro_timeout_s, c.hgt_fusion_timeout_s),
            "mag": self._mag.health(t, c.mag_timeout_s, c.reset_timeout_s),
        }
        gps = health["gps"]
        vel_ratio = pos_ratio = _NAN
        hgt = [health["baro"].test_ratio]
        if gps.present:
            vel_ratio, pos_ratio = self._worst_ratio(0, 3), self._worst_ratio(3, 5)
            if self._gnss_height_active():
                hgt.append(self._worst_ratio(5, 6))
        hgt = [r for r in hgt if r == r]
        flags = EstimatorFlags(0)
        if attitude:
            flags |= EstimatorFlags.ATTITUDE
        if xy:
            flags |= EstimatorFlags.VELOCITY_HORIZ | EstimatorFlags.POS_HORIZ_REL
            if self._gps_origin:
                flags |= EstimatorFlags.POS_HORIZ_ABS
        if z:
            flags |= EstimatorFlags.VELOCITY_VERT
        if _age(t, self._last_height_fused_s) <= c.dead_reckon_s:
            flags |= EstimatorFlags.POS_VERT_ABS
        if self._const_pos:
            flags |= EstimatorFlags.CONST_POS_MODE
        if self.gps_fusion:
            flags |= EstimatorFlags.PRED_POS_HORIZ_REL
            if self.config.gps_ctrl & GPS_CTRL_POS:
                flags |= EstimatorFlags.PRED_POS_HORIZ_ABS
        if gps.rejected:
            flags |= EstimatorFlags.GPS_GLITCH
        if self._accel_clipping(t) or self._accel_stuck(t):
            flags |= EstimatorFlags.ACCEL_ERROR
        reason = self.reason
        return EstimatorStatus(
            time_s=t, quaternion_wxyz=tuple(x[0:4]), eta_rad=_euler(*x[0:4]),
            zeta_ned_m=tuple(x[7:10]), v_I_ned_m_s=tuple(x[4:7]),
            w_frd_rad_s=(g[0] - x[10], g[1] - x[11], g[2] - x[12]),
            gyro_bias_rad_s=tuple(x[10:13]), accel_bias_m_s2=tuple(x[13:16]),
            baro_offset_m=x[16], covariance=P, flags=flags, attitude_valid=attitude,
            velocity_horiz_valid=xy, pos_horiz_valid=xy, vertical_valid=z,
            dead_reckoning=self._dead_reckoning(t), tilt_align=self.tilt_align,
            yaw_align=self.yaw_align, gps_fusion=self.gps_fusion, ready=not reason,
            reason=reason, vel_test_ratio=vel_ratio, pos_horiz_test_ratio=pos_ratio,
            pos_vert_test_ratio=sum(hgt) / len(hgt) if hgt else _NAN,
            mag_test_ratio=health["mag"].test_ratio,
            pos_horiz_accuracy_m=math.sqrt(P[6, 6] + P[7, 7]), pos_vert_accuracy_m=math.sqrt(P[8, 8]),
            reset_counter=self.reset_counter, health=health)

    # ---- validity ----------------------------------------------------------------------

    def _imu_stuck(self, t: float) -> bool:
        return self._gyro_stuck(t) or self._accel_stuck(t)

    def _gyro_stuck(self, t: float) -> bool:
        """The gyro has repeated one value for ``imu_stuck_s`` while the accelerometer moved
        (a real sensor's noise never repeats a value exactly)."""
        s = self.constants.imu_stuck_s
        return _age(t, self._gyro_changed_s) >= s and _age(t, self._accel_changed_s) < s

    def _accel_stuck(self, t: float) -> bool:
        s = self.constants.imu_stuck_s
        return _age(t, self._accel_changed_s) >= s and _age(t, self._gyro_changed_s) < s

    def _accel_clipping(self, t: float) -> bool:
        return _age(t, self._accel_clip_s) <= self.constants.clip_hold_s

    def _attitude_valid(self, t: float) -> bool:
        """Aligned, IMU data arriving, the gyro neither stuck nor clipping recently."""
        c = self.constants
        imu_present = max(_age(t, self._gyro_sample_s), _age(t, self._accel_sample_s)) <= c.imu_timeout_s
        return (self.initialised and self.tilt_align and imu_present and not self._gyro_stuck(t)
                and _age(t, self._gyro_clip_s) > c.clip_hold_s)

    def _xy_valid(self, t: float) -> bool:
        """PX4: horizontal position valid until EKF2_NOAID_TOUT without aiding."""
        return self.initialised and _age(t, self._last_horizontal_aiding_s) <= self._noaid_s

    def _z_valid(self, t: float) -> bool:
        return self.initialised and _age(t, self._last_height_fused_s) <= self._noaid_s

    def _dead_reckoning(self, t: float) -> bool:
        """Valid but propagated on the IMU alone for more than ``dead_reckon_s``."""
        return self._xy_valid(t) and _age(t, self._last_horizontal_aiding_s) > self.constants.dead_reckon_s

    def _imu_health(self, t: float) -> SensorHealth:
        imu, c = self._imu, self.constants
        present = _age(t, imu.last_sample_s) <= c.imu_timeout_s
        stuck = self._imu_stuck(t)
        gyro_clip = _age(t, self._gyro_clip_s) <= c.clip_hold_s
        reason = ("gyro stuck" if self._gyro_stuck(t) else "accelerometer stuck" if stuck
                  else "gyro clipping" if gyro_clip else "accelerometer clipping"
                  if self._accel_clipping(t) else "" if present else "no data")
        return SensorHealth(present=present, fused=present, rejected=False, timed_out=not present,
                            stuck=stuck, last_sample_s=imu.last_sample_s,
                            last_fused_s=imu.last_sample_s, innovation=(), innovation_variance=(),
                            test_ratio=_NAN, reason=reason)

    def _worst_ratio(self, start: int, stop: int) -> float:
        """sqrt of the largest GNSS test ratio of axes ``start:stop`` (velocity N, E, D,
        position N, E, D); NaN when none was computed."""
        r = max((r for r in self._gps_ratios[start:stop] if r == r), default=_NAN)
        return math.sqrt(r) if r == r else _NAN

    # ---- alignment ---------------------------------------------------------------------

    def _accumulate_alignment(self, t_s: float, accel) -> None:
        """Average the accelerometer (and the magnetometer) for ``align_s``, then set the
        tilt from gravity and the heading from the field (``docs/estimation.md``)."""
        c = self.constants
        if self._align_t0 != self._align_t0:
            self._align_t0 = t_s
        self._align_accel = [s + v for s, v in zip(self._align_accel, accel)]
        self._align_n += 1
        if t_s - self._align_t0 < c.align_s:
            return
        fx, fy, fz = (s / self._align_n for s in self._align_accel)
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        if not 0.5 * k.G_M_S2 < norm < 1.5 * k.G_M_S2:     # not at rest: start again
            self._align_t0, self._align_n, self._align_accel = t_s, 0, [0.0, 0.0, 0.0]
            self._align_mag, self._align_mag_n = [0.0, 0.0, 0.0], 0
            return
        roll = math.atan2(-fy, -fz)
        pitch = math.atan2(fx, math.hypot(fy, fz))
        x, P = self.x, self.P
        x[:] = 0.0
        x[0:4] = _quaternion(roll, pitch, 0.0)
        x[k.X_P + 2] = -self.initial_height_m
        self._fake_position, self._fake_noise_m = (0.0, 0.0), c.at_rest_noise_m
        P[:, :] = 0.0
        diag = ([c.initial_tilt_err_rad ** 2] * 3 + [c.initial_velocity_m_s ** 2] * 3
                + [c.at_rest_noise_m ** 2] * 2 + [self.config.baro_noise_m ** 2]
                + [c.switch_on_gyro_bias_rad_s ** 2] * 3 + [c.switch_on_accel_bias_m_s2 ** 2] * 3
                + [0.0])
        P[np.diag_indices(k.N_E)] = diag
        self.initialised = True
        self._hist[:, k.H_T] = -math.inf
        if self._align_mag_n:
            self._reset_yaw(*(s / self._align_mag_n for s in self._align_mag))

    def _reset_yaw(self, mx: float, my: float, mz: float) -> None:
        """Heading from the magnetometer at the estimated tilt (PX4's yaw alignment)."""
        roll, pitch, _ = _euler(*self.x[0:4].tolist())
        level = np.array(_quaternion(roll, pitch, 0.0))
        self.x[0:4] = level
        R = k.rotation(self.x)
        m_n = R[0, 0] * mx + R[0, 1] * my + R[0, 2] * mz
        m_e = R[1, 0] * mx + R[1, 1] * my + R[1, 2] * mz
        if m_n == 0.0 and m_e == 0.0:
            return
        yaw = self._declination_rad - math.atan2(m_e, m_n)
        self.x[0:4] = _quaternion(roll, pitch, yaw)
        self._uncorrelate(k.E_TH + 2, 1, self.config.head_noise_rad ** 2)
        self.yaw_align = True
        self.reset_counter += 1
        self._mag.reason = ""

    def _after_predict(self, t_s: float) -> None:
        """Tilt alignment, the GNSS data timeout, and the fake-position fusion PX4 does
        without aiding: before GNSS aiding (at rest, ``at_rest_noise_m``) and after
        EKF2_NOAID_TOUT without it (EKF2_NOAID_NOISE), fuse a constant horizontal position."""
        c = self.constants
        P = self.P
        if not self.tilt_align and P[0, 0] + P[1, 1] < c.tilt_align_rad ** 2:
            self.tilt_align = True
        if self.gps_fusion and _age(t_s, self._gps.last_sample_s) > c.gps_timeout_s:
            self.gps_fusion = False
            self._gps.reason = "no GPS data"
        if self._gps_origin and not self._xy_valid(t_s):
            if self._fake_position is None:
                self._fake_position = (float(self.x[k.X_P]), float(self.x[k.X_P + 1]))
                self._fake_noise_m = self.config.noaid_noise_m
        elif self._gps_origin:
            self._fake_position = None
        self._const_pos = self._fake_position is not None
        if self._const_pos:
            R = self._fake_noise_m ** 2
            for i in range(2):
                innov = self._fake_position[i] - self.x[k.X_P + i]
                self._fuse(self._unit[k.E_P + i], innov, R, math.inf)

    # ---- GNSS --------------------------------------------------------------------------

    def _gps_checks(self, fix) -> str:
        """PX4's GNSS quality checks (EKF2_REQ_*): '' if the fix passes, else why not."""
        cfg = self.config
        if fix.fix_type < _GPS_FIX_3D:
            return f"no 3D fix (fix type {fix.fix_type})"
        if fix.satellites_used < cfg.req_nsats:
            return f"{fix.satellites_used} satellites, EKF2_REQ_NSATS {cfg.req_nsats}"
        if not fix.eph_m <= cfg.req_eph_m:
            return f"eph {fix.eph_m:.1f} m > EKF2_REQ_EPH {cfg.req_eph_m:g} m"
        if not fix.epv_m <= cfg.req_epv_m:
            return f"epv {fix.epv_m:.1f} m > EKF2_REQ_EPV {cfg.req_epv_m:g} m"
        sacc = fix.speed_accuracy_m_s
        if sacc == sacc and not sacc <= cfg.req_sacc_m_s:
            return f"speed accuracy {sacc:.2f} m/s > EKF2_REQ_SACC {cfg.req_sacc_m_s:g} m/s"
        return ""

    def _gps_noise(self, fix) -> tuple[float, float, float]:
        """Variances (velocity, horizontal position, height): the reported accuracies,
        floored at EKF2_GPS_V_NOISE / EKF2_GPS_P_NOISE (1.5 x that for height), as PX4."""
        cfg = self.config
        sacc = fix.speed_accuracy_m_s
        v = max(cfg.gps_v_noise_m_s, sacc) if sacc == sacc else cfg.gps_v_noise_m_s
        return v * v, max(cfg.gps_p_noise_m, fix.eph_m) ** 2, max(1.5 * cfg.gps_p_noise_m, fix.epv_m) ** 2

    def _gnss_height_active(self) -> bool:
        """GNSS height is fused when it is the reference, or as PX4's fallback when the
        barometer has stopped."""
        if not self.config.gps_ctrl & GPS_CTRL_ALT:
            return False
        if self.config.hgt_ref == HGT_REF_GNSS:
            return True
        return (not self.config.baro_ctrl
                or _age(self.t_s, self._baro.last_sample_s) > self.constants.baro_timeout_s)

    def _history_row(self, t_meas: float) -> int:
        return int(np.argmin(np.abs(self._hist[:, k.H_T] - t_meas)))

    def _fuse_gps(self, t_s: float, fix) -> None:
        """Velocity (3 axes), horizontal position (2) and height (1), three aid sources as
        in PX4, against the state at the measurement time; each is fused only if every
        one of its axes passes its gate (test ratios from the covariance before fusion)."""
        cfg, c, P, hist = self.config, self.constants, self.P, self._hist
        i = self._history_row(t_s - self._gps_delay_s)
        R_v, R_p, R_h = self._gps_noise(fix)
        z = (*_float3(fix.velocity_ned_m_s), *_float3(fix.position_ned_m))
        groups = []
        if cfg.gps_ctrl & GPS_CTRL_VEL:
            groups.append(("vel", (0, 1, 2), R_v, cfg.gps_v_gate_sd))
        if cfg.gps_ctrl & GPS_CTRL_POS:
            groups.append(("pos", (3, 4), R_p, cfg.gps_p_gate_sd))
        if self._gnss_height_active():
            groups.append(("hgt", (5,), R_h, cfg.baro_gate_sd))
        innovation, variance, ratios = [_NAN] * 6, [_NAN] * 6, [_NAN] * 6
        rejected = []
        for name, axes, R, gate in groups:
            for a in axes:
                innovation[a] = z[a] - hist[i, _HIST_COLUMN[a]]
                variance[a] = P[3 + a, 3 + a] + R
                ratios[a] = innovation[a] ** 2 / (gate * gate * variance[a])
            if max(ratios[a] for a in axes) > 1.0:
                rejected.append(name)
                continue
            self._gps_fused_s[name] = t_s
            for a in axes:          # sequential scalar updates: each innovation from the state now
                self._fuse(self._unit[3 + a], z[a] - hist[i, _HIST_COLUMN[a]], R, gate, True)
        self._gps_ratios = ratios
        worst = max((r for r in ratios if r == r), default=_NAN)
        fused = len(rejected) < len(groups)
        self._gps.record(t_s, fused, innovation, variance, worst,
                         f"GNSS {', '.join(rejected)} rejected" if rejected else "",
                         rejected=bool(rejected))
        if self._gps_fused_s["vel"] == t_s or self._gps_fused_s["pos"] == t_s:
            self._last_horizontal_aiding_s = t_s
        if self._gps_fused_s["hgt"] == t_s:
            self._last_height_fused_s = t_s
        reference = "pos" if cfg.gps_ctrl & GPS_CTRL_POS else "vel"
        if reference in rejected and _age(t_s, self._gps_fused_s[reference]) > c.reset_timeout_s:
            self._reset_to_gps(t_s, fix)        # rejected for too long: believe the receiver
        elif "hgt" in rejected and _age(t_s, self._gps_fused_s["hgt"]) > c.hgt_fusion_timeout_s:
            self._reset_height_to_gps(t_s, fix)

    def _reset_to_gps(self, t_s: float, fix) -> None:
        """Velocity and position (height too when GNSS is the height source) to the fix,
        propagated over the delay with its velocity; covariances to the fix's noise."""
        cfg, x, hist = self.config, self.x, self._hist
        R_v, R_p, _ = self._gps_noise(fix)
        v = _float3(fix.velocity_ned_m_s)
        p = [pi + vi * self._gps_delay_s for pi, vi in zip(_float3(fix.position_ned_m), v)]
        shift = np.zeros(6)
        if cfg.gps_ctrl & GPS_CTRL_VEL:
            shift[3:6] = np.array(v) - x[k.X_V:k.X_V + 3]
            x[k.X_V:k.X_V + 3] = v
            self._uncorrelate(k.E_V, 3, R_v)
        shift[0:2] = np.array(p[0:2]) - x[k.X_P:k.X_P + 2]
        x[k.X_P:k.X_P + 2] = p[0:2]
        self._uncorrelate(k.E_P, 2, R_p)
        hist[:, k.H_P:k.H_P + 2] += shift[0:2]
        hist[:, k.H_V:k.H_V + 3] += shift[3:6]
        if self._gnss_height_active():
            self._reset_height_to_gps(t_s, fix)
        for name in self._gps_fused_s:
            self._gps_fused_s[name] = t_s
        self._gps_ratios = [_NAN] * 6
        self._gps.record(t_s, True, (_NAN,) * 6, (_NAN,) * 6, _NAN)
        self._last_horizontal_aiding_s = t_s
        self._fake_position = None
        self._const_pos = False
        self.reset_counter += 1

    def _reset_height_to_gps(self, t_s: float, fix) -> None:
        """Height to the fix's (propagated over the delay); the baro offset moves with it."""
        _, _, R_h = self._gps_noise(fix)
        x = self.x
        down = float(fix.position_ned_m[2]) + float(fix.velocity_ned_m_s[2]) * self._gps_delay_s
        dz = down - x[k.X_P + 2]
        x[k.X_P + 2] = down
        x[k.X_BB] += dz                     # the baro keeps agreeing with the new height
        self._hist[:, k.H_P + 2] += dz
        self._uncorrelate(k.E_P + 2, 1, R_h)
        self._last_height_fused_s = self._gps_fused_s["hgt"] = t_s
        self.reset_counter += 1

    def _reset_baro(self, altitude_m: float) -> None:
        """Baro rejected for PX4's hgt_fusion_timeout_max: as the reference, reset the
        height to it; otherwise learn its offset again."""
        x = self.x
        if self.config.hgt_ref == HGT_REF_BARO:
            x[k.X_P + 2] = x[k.X_BB] - altitude_m
            self._uncorrelate(k.E_P + 2, 1, self.config.baro_noise_m ** 2)
            self.reset_counter += 1
        else:
            x[k.X_BB] = altitude_m + x[k.X_P + 2]
            self._uncorrelate(k.E_BB, 1, self.config.baro_noise_m ** 2)
        self._baro.rejected_since_s = _NAN

    # ---- helpers -----------------------------------------------------------------------

    def _fuse(self, H, innov: float, R: float, gate_sd: float, force: bool = False):
        c = self.constants
        S, ratio = k.fuse(self.x, self.P, H, innov, R, gate_sd, force, self._hist,
                          c.gyro_bias_limit_rad_s, c.accel_bias_limit_m_s2)
        return S, ratio

    def _uncorrelate(self, start: int, n: int, variance: float) -> None:
        """Zero the covariance rows and columns ``start:start+n`` and set their variance."""
        P = self.P
        P[start:start + n, :] = 0.0
        P[:, start:start + n] = 0.0
        for i in range(start, start + n):
            P[i, i] = variance
