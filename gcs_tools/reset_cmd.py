"""``sectorpilot reset``: put a disarmed SITL vehicle back at rest on the ground, without a restart.

Sends the dialect's MAV_CMD_SECTORPILOT_RESET (docs/sitl.md, *Reset*) as COMMAND_LONG over
pymavlink and returns once the vehicle is reset, disarmed, on the ground and ready to arm
(SYS_STATUS' pre-arm check healthy). :func:`reset_vehicle` is the same on an open connection:
the ``sitl`` pytest fixture's :meth:`~gcs_tools.pytest_plugin.SitlHandle.reset` uses it.
"""

from __future__ import annotations

import argparse
import math
import time

from mavkit.reset import MAV_CMD_SECTORPILOT_RESET, reset_pose

DEFAULT_URL = "udpin:127.0.0.1:14550"
DEFAULT_TIMEOUT_S = 10.0
MAV_RESULT_ACCEPTED, MAV_RESULT_IN_PROGRESS = 0, 5
MAV_STATE_STANDBY = 3
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_LANDED_STATE_ON_GROUND = 1
MAV_SYS_STATUS_PREARM_CHECK = 0x10000000
MAV_CMD_COMPONENT_ARM_DISARM, KILL_MAGIC = 400, 21196


class ResetError(Exception):
    """The vehicle refused the reset or did not get ready in time (one line)."""


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reset", help="reset a disarmed SITL vehicle to rest on the ground, without restarting it",
        description="Send the sectorpilot dialect's MAV_CMD_SECTORPILOT_RESET: the simulator puts the "
                    "vehicle at rest on the ground at the pose (failures cleared, battery full) and the "
                    "autopilot clears its controller, sector monitor, navigator, mission, geofence, "
                    "rally points, failsafes and home; parameters stay and simulation time goes on. "
                    "Returns when the vehicle is ready to arm. Refused while armed.")
    p.add_argument("--north", type=float, default=0.0, metavar="M", help="north of the origin, m (default 0)")
    p.add_argument("--east", type=float, default=0.0, metavar="M", help="east of the origin, m (default 0)")
    p.add_argument("--yaw", type=float, default=0.0, metavar="DEG", help="heading, deg (default 0)")
    p.add_argument("--force", action="store_true",
                   help="disarm first, even in the air (PX4's kill: the motors stop)")
    p.add_argument("--restore-params", action="store_true",
                   help="the parameters back to their values at start too (defaults and --param)")
    p.add_argument("--connect", default=DEFAULT_URL, metavar="URL",
                   help=f"pymavlink connection string (default: {DEFAULT_URL}, the GCS port)")
    p.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, metavar="S",
                   help=f"seconds to wait for the vehicle (default: {DEFAULT_TIMEOUT_S:g})")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from .cli import UsageError
    pose = reset_pose(args.north, args.east, 0.0, args.yaw)
    if isinstance(pose, str) or not all(map(math.isfinite, (args.north, args.east, args.yaw))):
        raise UsageError(pose if isinstance(pose, str) else "--north, --east and --yaw must be finite")
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise UsageError(f"--timeout must be positive, got {args.timeout:g}")
    conn = _connect(args.connect)
    try:
        sysid = wait_heartbeat(conn, args.timeout)
        if sysid is None:
            raise UsageError(f"no vehicle heartbeat on {args.connect} within {args.timeout:g} s")
        reset_vehicle(conn, sysid, args.north, args.east, args.yaw, args.timeout, force=args.force,
                      restore_params=args.restore_params)
    except ResetError as exc:
        print(f"sectorpilot reset: {exc}", flush=True)
        return 1
    finally:
        conn.close()
    print(f"vehicle {sysid} reset at north {args.north:g} m, east {args.east:g} m, yaw {args.yaw:g} deg: "
          "disarmed, on the ground, ready to arm", flush=True)
    return 0


def _connect(url: str):
    from pymavlink import mavutil

    from .cli import UsageError
    try:
        return mavutil.mavlink_connection(url, source_system=255, source_component=190)
    except (OSError, ValueError) as exc:
        raise UsageError(f"--connect {url}: {exc}") from None


def wait_heartbeat(conn, timeout_s: float) -> int | None:
    """The system id of the first autopilot heartbeat (component 1), or None."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
        if msg is not None and msg.get_srcComponent() == 1 and msg.type != 6:     # not a GCS
            conn.target_system, conn.target_component = msg.get_srcSystem(), 1
            return msg.get_srcSystem()
    return None


def reset_vehicle(conn, sysid: int, north_m: float = 0.0, east_m: float = 0.0, yaw_deg: float = 0.0,
                  timeout_s: float = DEFAULT_TIMEOUT_S, *, force: bool = False,
                  restore_params: bool = False) -> float:
    """Reset vehicle ``sysid`` on the pymavlink connection ``conn`` and return, once it is
    disarmed, on the ground and ready to arm, its simulation time (s, from ATTITUDE) then;
    :class:`ResetError` with the vehicle's reason (its STATUSTEXT) if it refuses, or if it is
    not ready within ``timeout_s``. ``force``: disarm first, even in the air (the kill
    switch); ``restore_params``: the parameters go back to their values at start (param5).
    The command goes again every second without an answer."""
    deadline = time.monotonic() + timeout_s
    if force:
        _kill(conn, sysid, deadline)
    reason = None
    accepted = in_progress = False
    sent_s, confirmation = -math.inf, 0
    armed = landed = ready = time_s = None
    while time.monotonic() < deadline:
        now = time.monotonic()
        if not (accepted or in_progress) and now - sent_s >= 1.0:
            conn.mav.command_long_send(sysid, 1, MAV_CMD_SECTORPILOT_RESET, confirmation,
                                       north_m, east_m, 0.0, yaw_deg, float(restore_params), 0, 0)
            sent_s, confirmation = now, min(confirmation + 1, 255)
        msg = conn.recv_match(type=["COMMAND_ACK", "STATUSTEXT", "HEARTBEAT", "EXTENDED_SYS_STATE",
                                    "SYS_STATUS", "ATTITUDE"], blocking=True, timeout=0.1)
        if msg is None or msg.get_srcSystem() != sysid or msg.get_srcComponent() != 1:
            continue
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            if msg.text.startswith("Reset"):
                reason = msg.text
        elif kind == "COMMAND_ACK" and msg.command == MAV_CMD_SECTORPILOT_RESET:
            if msg.result == MAV_RESULT_ACCEPTED:
                accepted = True
            elif msg.result == MAV_RESULT_IN_PROGRESS:
                in_progress = True
            else:
                raise ResetError(_refusal(conn, sysid, reason, msg.result))
        elif not accepted:
            continue                    # what the vehicle said before it reset
        elif kind == "HEARTBEAT":
            armed = bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
        elif kind == "EXTENDED_SYS_STATE":
            landed = msg.landed_state == MAV_LANDED_STATE_ON_GROUND
        elif kind == "SYS_STATUS":
            ready = bool(msg.onboard_control_sensors_health & MAV_SYS_STATUS_PREARM_CHECK)
        elif kind == "ATTITUDE":
            time_s = msg.time_boot_ms * 1e-3
        if accepted and armed is False and landed and ready and time_s is not None:
            return time_s
    state = ("no final answer" if not accepted else
             f"armed {armed}, on the ground {landed}, pre-arm checks {'pass' if ready else 'fail'}")
    raise ResetError(f"vehicle {sysid} not reset and ready within {timeout_s:g} s ({state})")


def _kill(conn, sysid: int, deadline: float) -> None:
    """Disarm with PX4's force (kill) magic, wherever the vehicle is."""
    sent_s = -math.inf
    while time.monotonic() < deadline:
        if time.monotonic() - sent_s >= 1.0:
            conn.mav.command_long_send(sysid, 1, MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, KILL_MAGIC, 0, 0, 0, 0, 0)
            sent_s = time.monotonic()
        msg = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.1)
        if (msg is not None and msg.get_srcSystem() == sysid and msg.command == MAV_CMD_COMPONENT_ARM_DISARM
                and msg.result == MAV_RESULT_ACCEPTED):
            return
    raise ResetError(f"vehicle {sysid} did not accept the forced disarm")


def _refusal(conn, sysid: int, reason: str | None, result: int) -> str:
    """The vehicle's reason: its STATUSTEXT, which follows the ACK at once."""
    end = time.monotonic() + 1.0
    while reason is None and time.monotonic() < end:
        msg = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=0.1)
        if msg is not None and msg.get_srcSystem() == sysid and msg.text.startswith("Reset"):
            reason = msg.text
    return reason or f"reset refused (MAV_RESULT {result})"
