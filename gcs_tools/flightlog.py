"""Read a sectorpilot ``.tlog`` into arrays: position, setpoint, attitude, mode, sector status,
and, when the log holds them, the simulator's truth and the autopilot's estimate.

The truth is HIL_STATE_QUATERNION (lat/lon degE7, alt mm AMSL, vx..vz cm/s NED,
attitude_quaternion), put into the local NED frame of the log's first HOME_POSITION (or
PX4 SITL's default home, the origin of both processes, when the log has none). The estimate
is the autopilot's ODOMETRY (frame MAV_FRAME_LOCAL_NED, not the simulator's MOCAP-type
state message; velocity NED, or FRD rotated by q when its child frame is BODY_FRD), else
LOCAL_POSITION_NED with ATTITUDE.

Times are the autopilot's ``time_boot_ms`` (simulation time since boot) where a
message carries it, so a log of a ``--speed max`` run shows simulated seconds;
HEARTBEATs, which carry none, use the tlog timestamp relative to the first frame
(also simulation time, see docs/sitl.md "Telemetry logs").
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from autopilot.core.stability import Status
from verification.plotting import SectorSeries
from verification.schema import LOOP_NAMES, estimation_errors

from .modes import mode_name
from .progress import Progress


class LogError(ValueError):
    """A log that cannot be used (missing, unreadable, no stability messages)."""


SECTOR_FIELDS = ("t_s", "k", "a", "bound", "margin", "input_energy", "a_windowed", "status")


@dataclass
class LoopLog:
    name: str
    rows: list[tuple] = field(default_factory=list)      # SECTOR_FIELDS

    def column(self, name: str) -> np.ndarray:
        i = SECTOR_FIELDS.index(name)
        return np.array([r[i] for r in self.rows], dtype=float)

    @property
    def final(self) -> dict:
        """The loop's last SECTOR_STABILITY_STATUS as a dict (NaN -> None)."""
        row = dict(zip(SECTOR_FIELDS, self.rows[-1]))
        out = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}
        out["status"] = Status.key_of(row["status"])
        return out

    def series(self) -> SectorSeries:
        return SectorSeries(self.column("t_s"), self.column("a"), self.column("a_windowed"),
                            float(self.rows[-1][1]))


@dataclass
class StateSeries:
    """A vehicle state over time (truth or estimate), local NED."""

    source: str                         # the messages it came from
    t_s: np.ndarray
    position_ned_m: np.ndarray          # (n, 3)
    velocity_ned_m_s: np.ndarray        # (n, 3)
    euler_rad: np.ndarray               # (n, 3) roll, pitch, yaw


@dataclass
class FlightLog:
    path: Path
    position_t_s: np.ndarray
    position_ned_m: np.ndarray          # (n, 3)
    target_t_s: np.ndarray
    target_ned_m: np.ndarray            # (m, 3) conditioned setpoint zeta_d
    target_yaw_rad: np.ndarray
    attitude_t_s: np.ndarray
    yaw_rad: np.ndarray
    modes: list[tuple[float, str, bool]]   # (t_s, mode, armed) at every change
    loops: dict[str, LoopLog]
    messages: int
    truth: StateSeries | None = None
    estimate: StateSeries | None = None
    home_note: str = ""

    def estimation_matched(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """(t_s, position, velocity, Euler error) at the estimate's times, each estimate sample
        against the truth sample nearest in time; None without both."""
        if self.truth is None or self.estimate is None:
            return None
        est, truth = self.estimate, self.truth
        i = nearest(truth.t_s, est.t_s)
        return (est.t_s, est.position_ned_m - truth.position_ned_m[i],
                est.velocity_ned_m_s - truth.velocity_ned_m_s[i], est.euler_rad - truth.euler_rad[i])

    def estimation_error(self) -> dict | None:
        """The estimation error per state (:func:`verification.schema.estimation_errors`) with
        ``samples``, ``truth`` and ``estimate`` (their sources); None without both."""
        m = self.estimation_matched()
        if m is None:
            return None
        t, dp, dv, de = m
        return {**estimation_errors(dp, dv, de), "samples": int(len(t)), "truth": self.truth.source,
                "estimate": self.estimate.source}

    def estimation_missing(self) -> str:
        """Why there is no estimation error: one line ('' when there is one)."""
        if self.truth is None:
            return ("no ground truth in the log (no HIL_STATE_QUATERNION from the simulator): "
                    "no estimation error")
        if self.estimate is None:
            return "no estimate in the log (no ODOMETRY or LOCAL_POSITION_NED with ATTITUDE): no estimation error"
        return ""

    @property
    def gains(self) -> dict[str, float]:
        """k of each loop as logged (float32)."""
        return {name: float(log.rows[-1][1]) for name, log in self.loops.items()}

    def tracking(self) -> dict | None:
        """|zeta_d - zeta| with each setpoint matched to the position sample nearest in time."""
        m = self.matched()
        if m is None:
            return None
        _, err = m
        e = np.linalg.norm(err, axis=1)
        return {"rms_m": float(np.sqrt(np.mean(e ** 2))), "max_m": float(e.max()), "final_m": float(e[-1]),
                "samples": int(len(e))}

    def matched(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(t_s, zeta_d - zeta) at the setpoint times (POSITION_TARGET_LOCAL_NED vs LOCAL_POSITION_NED)."""
        if len(self.target_t_s) == 0 or len(self.position_t_s) == 0:
            return None
        idx = nearest(self.position_t_s, self.target_t_s)
        return self.target_t_s, self.target_ned_m - self.position_ned_m[idx]


def nearest(t_ref: np.ndarray, t_query: np.ndarray) -> np.ndarray:
    """Index into sorted ``t_ref`` of the sample nearest each of ``t_query``."""
    i = np.clip(np.searchsorted(t_ref, t_query), 1, max(len(t_ref) - 1, 1))
    if len(t_ref) == 1:
        return np.zeros(len(t_query), dtype=int)
    left = t_ref[i - 1]
    right = t_ref[i]
    return np.where(np.abs(t_query - left) <= np.abs(right - t_query), i - 1, i)


def _mode(hb) -> str:
    return mode_name(hb.custom_mode)


def read_log(path: str | os.PathLike, progress: bool = True) -> FlightLog:
    """Parse a tlog; raise :class:`LogError` for a missing file or one without sector status."""
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file")
    if not path.is_file():
        raise LogError(f"{path}: not a file")
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            f.read(1)
    except OSError as exc:
        raise LogError(f"{path}: cannot read: {exc.strerror or exc}") from None

    from pymavlink import mavutil

    from autopilot.mavlink.dialect import use_dialect
    use_dialect()
    try:
        conn = mavutil.mavlink_connection(str(path), dialect="sectorpilot", robust_parsing=True)
    except Exception as exc:                            # noqa: BLE001 - pymavlink raises anything
        raise LogError(f"{path}: cannot open as a tlog: {exc}") from None

    pos_t, pos, tgt_t, tgt, tgt_yaw, att_t, yaw = [], [], [], [], [], [], []
    vel, roll_pitch = [], []
    truth_rows, odometry_rows = [], []      # (t, lat, lon, alt, vn, ve, vd, q) / (t, x, y, z, vx, vy, vz, q, child)
    home = None
    modes: list[tuple[float, str, bool]] = []
    loops = {name: LoopLog(name) for name in LOOP_NAMES}
    t0 = None
    count = 0
    bar = Progress(f"reading {path.name}", total=size, enabled=progress)
    try:
        while True:
            try:
                m = conn.recv_match()
            except Exception as exc:                    # noqa: BLE001 - a corrupt frame
                raise LogError(f"{path}: not a readable tlog: {exc}") from None
            if m is None:
                break
            count += 1
            if count % 500 == 0:
                bar.update(conn.f.tell())
            kind = m.get_type()
            if t0 is None:
                t0 = getattr(m, "_timestamp", 0.0)
            if kind == "LOCAL_POSITION_NED":
                pos_t.append(m.time_boot_ms * 1e-3)
                pos.append((m.x, m.y, m.z))
                vel.append((m.vx, m.vy, m.vz))
            elif kind == "POSITION_TARGET_LOCAL_NED":
                tgt_t.append(m.time_boot_ms * 1e-3)
                tgt.append((m.x, m.y, m.z))
                tgt_yaw.append(m.yaw)
            elif kind == "ATTITUDE":
                att_t.append(m.time_boot_ms * 1e-3)
                yaw.append(m.yaw)
                roll_pitch.append((m.roll, m.pitch))
            elif kind == "HIL_STATE_QUATERNION":
                truth_rows.append((m.time_usec * 1e-6, m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3,
                                   m.vx * 1e-2, m.vy * 1e-2, m.vz * 1e-2, tuple(m.attitude_quaternion)))
            elif kind == "ODOMETRY":
                if m.frame_id == _FRAME_LOCAL_NED and m.estimator_type != _ESTIMATOR_MOCAP:
                    odometry_rows.append((m.time_usec * 1e-6, m.x, m.y, m.z, m.vx, m.vy, m.vz, tuple(m.q),
                                          m.child_frame_id))
            elif kind == "HOME_POSITION" and home is None:
                home = ((m.latitude * 1e-7, m.longitude * 1e-7, m.altitude * 1e-3), (m.x, m.y, m.z))
            elif kind == "SECTOR_STABILITY_STATUS":
                if 0 <= m.loop < len(LOOP_NAMES) and m.status != Status.IDLE:   # idle: no new samples
                    loops[LOOP_NAMES[m.loop]].rows.append(
                        (m.time_boot_ms * 1e-3, m.k, m.a, m.bound, m.margin, m.input_energy, m.a_windowed,
                         m.status))
            elif kind == "HEARTBEAT" and m.get_srcComponent() == 1 and m.type != 6:   # not a GCS
                from pymavlink import mavutil as mu
                armed = bool(m.base_mode & mu.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                mode = _mode(m)
                if not modes or modes[-1][1:] != (mode, armed):
                    modes.append((m._timestamp - t0, mode, armed))
    except BaseException:
        bar.abort()
        raise
    finally:
        conn.close()
    if count == 0 or not any(lg.rows for lg in loops.values()):
        bar.abort()
    else:
        bar.done(f"{count} messages")
    if count == 0:
        raise LogError(f"{path}: no MAVLink messages (not a tlog?)")
    loops = {name: log for name, log in loops.items() if log.rows}
    if not loops:
        raise LogError(f"{path}: no SECTOR_STABILITY_STATUS messages in the log")

    def arr(values, cols=None):
        a = np.array(values, dtype=float)
        return a.reshape(-1, cols) if cols else a

    def sort(t, *cols):
        order = np.argsort(t, kind="stable")
        return (t[order], *(c[order] for c in cols))

    pt, pp, pv = sort(arr(pos_t), arr(pos, 3), arr(vel, 3))
    tt, tp, ty = sort(arr(tgt_t), arr(tgt, 3), arr(tgt_yaw))
    at, ay, arp = sort(arr(att_t), arr(yaw), arr(roll_pitch, 2))
    truth, home_note = _truth(truth_rows, home)
    if odometry_rows:
        estimate = _odometry(odometry_rows)
    elif len(pt) and len(at):
        i = nearest(at, pt)
        estimate = StateSeries("LOCAL_POSITION_NED + ATTITUDE", pt, pp, pv,
                               np.column_stack([arp[i], ay[i]]))
    else:
        estimate = None
    return FlightLog(path=path, position_t_s=pt, position_ned_m=pp, target_t_s=tt, target_ned_m=tp,
                     target_yaw_rad=ty, attitude_t_s=at, yaw_rad=ay, modes=modes, loops=loops,
                     messages=count, truth=truth, estimate=estimate, home_note=home_note)


_FRAME_LOCAL_NED = 1            # MAV_FRAME_LOCAL_NED
_FRAME_BODY_FRD = 12            # MAV_FRAME_BODY_FRD
_ESTIMATOR_MOCAP = 6            # MAV_ESTIMATOR_TYPE_MOCAP: the simulator's state message


def _euler(q) -> np.ndarray:
    """(n, 4) quaternions [w, x, y, z] -> (n, 3) roll, pitch, yaw (3-2-1)."""
    w, x, y, z = np.asarray(q, float).T
    return np.column_stack([np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
                            np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0)),
                            np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))])


def _rotate(q, v) -> np.ndarray:
    """R(q) v per row: FRD vectors into NED."""
    from scipy.spatial.transform import Rotation
    q = np.asarray(q, float)
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]).apply(np.asarray(v, float))


def _truth(rows: list, home) -> tuple[StateSeries | None, str]:
    from mavkit.geo import PX4_SITL_HOME, geodetic_to_ned
    if home is None:
        origin, offset = PX4_SITL_HOME, (0.0, 0.0, 0.0)
        note = "PX4 SITL's default home (no HOME_POSITION in the log)"
    else:
        origin, offset = home
        note = "the log's HOME_POSITION"
    if not rows:
        return None, note
    rows.sort(key=lambda r: r[0])
    t = np.array([r[0] for r in rows])
    ned = np.array([geodetic_to_ned(lat, lon, alt, origin) for _, lat, lon, alt, *_ in rows]) + np.array(offset)
    vel = np.array([r[4:7] for r in rows])
    return StateSeries("HIL_STATE_QUATERNION", t, ned, vel, _euler([r[7] for r in rows])), note


def _odometry(rows: list) -> StateSeries:
    rows.sort(key=lambda r: r[0])
    t = np.array([r[0] for r in rows])
    q = np.array([r[7] for r in rows])
    vel = np.array([r[4:7] for r in rows])
    body = np.array([r[8] == _FRAME_BODY_FRD for r in rows])
    if body.any():
        vel[body] = _rotate(q[body], vel[body])
    return StateSeries("ODOMETRY", t, np.array([r[1:4] for r in rows]), vel, _euler(q))


def write_figures(log: FlightLog, out_dir: Path, title: str | None = None, progress: bool = True):
    """trajectory.png, tracking_error.png, sector.png from a log; returns the :class:`Figure` s."""
    from verification.plotting import sector_figure, tracking_error_figure, trajectory_figure

    out_dir = Path(out_dir)
    title = title or log.path.name
    figures = []
    bar = Progress("drawing figures", total=3, enabled=progress)
    if len(log.position_t_s) and len(log.target_t_s):
        psi = psi_d = None
        if len(log.attitude_t_s):
            # yaw at the position samples; both unwrapped so a +-180 deg sweep draws continuously
            psi = np.unwrap(log.yaw_rad[nearest(log.attitude_t_s, log.position_t_s)])
            psi_d = np.unwrap(log.target_yaw_rad)
        figures.append(trajectory_figure(out_dir / "trajectory.png", title, log.position_t_s,
                                         log.position_ned_m, log.target_ned_m, psi, psi_d,
                                         t_d_s=log.target_t_s))
        bar.update(1)
        t, err = log.matched()
        figures.append(tracking_error_figure(out_dir / "tracking_error.png", title, t, err))
        bar.update(2)
    else:
        print("sectorpilot: no LOCAL_POSITION_NED / POSITION_TARGET_LOCAL_NED in the log: "
              "no trajectory figures", file=sys.stderr)
    figures.append(sector_figure(out_dir / "sector.png", title,
                                 {name: lg.series() for name, lg in log.loops.items()}))
    if log.estimation_matched() is not None:
        from verification.plotting import estimation_figure
        t, dp, dv, de = log.estimation_matched()
        i = nearest(log.truth.t_s, t)
        figures.append(estimation_figure(out_dir / "estimation.png", title, t, log.truth.position_ned_m[i],
                                         log.estimate.position_ned_m, dp, dv, de))
    bar.done(", ".join(f.path.name for f in figures))
    return figures
