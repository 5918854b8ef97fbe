"""What the vehicle answers to ground-station messages.

One method per message type, found by name (``on_COMMAND_LONG``); commands are
dispatched on their id to small functions that check their parameters and ask
the :class:`~autopilot.vehicle.Vehicle`. Every command is answered with a
COMMAND_ACK from our component to its sender (unknown ones UNSUPPORTED, bad
parameters DENIED); handling is idempotent, so a retransmission gets the same
answer. Refusal reasons queue on the vehicle as events, which the node sends as
STATUSTEXT right after the replies. Nothing a client sends can raise out of here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from mavkit.reset import reset_pose

from ..commander import Verdict
from ..commander import failures as injection
from ..navigator.modes import FlightMode, mode_from_custom_mode, mode_from_px4, mode_from_standard
from ..navigator.offboard import OffboardSetpoint
from ..vehicle import Vehicle
from .dialect import mavlink as mav
from .telemetry import Scheduler, VehicleTelemetry
from .translate import geodetic_to_ned, quaternion_to_euler

ARM_FORCE_MAGIC = (21196, 2989)         # MAVSDK/PX4 force (and kill), QGroundControl force arm
POS_IGNORE, VEL_IGNORE, YAW_IGNORE, YAW_RATE_IGNORE = 0b111, 0b111000, 1 << 10, 1 << 11
GLOBAL_AMSL = {mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_INT}
GLOBAL_RELATIVE = {mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                   mav.MAV_FRAME_GLOBAL_TERRAIN_ALT, mav.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT}
FTP_NAK, FTP_FILE_NOT_FOUND = 129, 10
ROLL_RATE_IGNORE, PITCH_RATE_IGNORE, YAW_RATE_IGNORE_ATT = 1, 2, 4     # ATTITUDE_TARGET_TYPEMASK
THROTTLE_IGNORE, ATTITUDE_IGNORE = 64, 128

ACCEPTED, DENIED, UNSUPPORTED, FAILED = (mav.MAV_RESULT_ACCEPTED, mav.MAV_RESULT_DENIED,
                                         mav.MAV_RESULT_UNSUPPORTED, mav.MAV_RESULT_FAILED)
IN_PROGRESS = mav.MAV_RESULT_IN_PROGRESS


@dataclass
class Command:
    """One COMMAND_LONG or COMMAND_INT, normalised (x, y are degE7 for COMMAND_INT)."""

    command: int
    params: tuple[float, ...]           # param1..param7 (COMMAND_INT: x, y as float degE7, z)
    frame: int | None = None            # COMMAND_INT only
    is_int: bool = False
    replies: list = field(default_factory=list)     # messages to send after the ACK

    def p(self, i: int) -> float:
        return self.params[i - 1]


class GcsHandlers:
    """Every ground-station message in, the replies out: ``handle(msg)`` dispatches on the
    message type to ``on_<TYPE>`` and commands on their id to one small function each."""

    def __init__(self, vehicle: Vehicle, sysid: int, compid: int, telemetry: VehicleTelemetry,
                 scheduler: Scheduler, params=None, missions=None,
                 now_wall_s: Callable[[], float] = lambda: 0.0):
        self.vehicle, self.sysid, self.compid = vehicle, sysid, compid
        self.telemetry, self.scheduler = telemetry, scheduler
        self.params, self.missions = params, missions
        self.now_wall_s = now_wall_s
        self._builders = telemetry.builders()
        self._commands: dict[int, Callable[[Command], int]] = {
            mav.MAV_CMD_COMPONENT_ARM_DISARM: self._arm_disarm,
            mav.MAV_CMD_NAV_TAKEOFF: self._takeoff,
            mav.MAV_CMD_NAV_LAND: lambda c: self._result(vehicle.land()),
            mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: lambda c: self._result(vehicle.return_to_launch()),
            mav.MAV_CMD_NAV_LOITER_UNLIM: lambda c: self._result(vehicle.set_mode(FlightMode.HOLD)),
            mav.MAV_CMD_DO_PAUSE_CONTINUE: self._pause_continue,
            mav.MAV_CMD_DO_REPOSITION: self._reposition,
            mav.MAV_CMD_DO_SET_MODE: self._do_set_mode,
            mav.MAV_CMD_DO_SET_STANDARD_MODE: self._set_standard_mode,
            mav.MAV_CMD_DO_CHANGE_SPEED: self._change_speed,
            mav.MAV_CMD_CONDITION_YAW: self._condition_yaw,
            mav.MAV_CMD_DO_SET_HOME: self._set_home,
            mav.MAV_CMD_MISSION_START: self._mission_start,
            mav.MAV_CMD_DO_SET_MISSION_CURRENT: self._set_mission_current,
            mav.MAV_CMD_REQUEST_MESSAGE: self._request_message,
            mav.MAV_CMD_SET_MESSAGE_INTERVAL: self._set_message_interval,
            mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._autopilot_capabilities,
            mav.MAV_CMD_GET_HOME_POSITION: lambda c: self._reply(c, self.telemetry.home_position()),
            mav.MAV_CMD_INJECT_FAILURE: self._inject_failure,
            mav.MAV_CMD_SECTORPILOT_RESET: self._reset,
        }
        self._reset_requesters: list[tuple[int, int]] = []     # who waits for the reset's final ACK

    # -- dispatch ---------------------------------------------------------------------------
    def handle(self, msg) -> list:
        handler = getattr(self, f"on_{msg.get_type()}", None)
        if handler is None:
            return []
        try:
            return handler(msg)
        except (ValueError, TypeError, OverflowError, KeyError, IndexError):
            return []           # malformed content: dropped, the vehicle flies on

    def poll(self) -> list:
        """Wall-clock timeouts of the transfer protocols."""
        return self.missions.poll(self.now_wall_s()) if self.missions else []

    def _for_us(self, msg) -> bool:
        return (getattr(msg, "target_system", 0) in (0, self.sysid)
                and getattr(msg, "target_component", 0) in (0, self.compid))

    # -- commands ---------------------------------------------------------------------------
    def on_COMMAND_LONG(self, msg) -> list:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        return self._command(msg, Command(msg.command, tuple(float(p) for p in params)))

    def on_COMMAND_INT(self, msg) -> list:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
        return self._command(msg, Command(msg.command, tuple(float(p) for p in params),
                                          frame=msg.frame, is_int=True))

    def _command(self, msg, cmd: Command) -> list:
        if not self._for_us(msg):
            return []
        handler = self._commands.get(cmd.command)
        queued = len(self.vehicle.events)
        result = UNSUPPORTED if handler is None else handler(cmd)
        if result == DENIED and len(self.vehicle.events) == queued:      # every denial says why
            self.vehicle.refuse(f"{_command_name(cmd.command)} denied: invalid parameters")
        ack = mav.MAVLink_command_ack_message(cmd.command, result, 0, 0, msg.get_srcSystem(),
                                              msg.get_srcComponent())
        if result == IN_PROGRESS and cmd.command == mav.MAV_CMD_SECTORPILOT_RESET:
            requester = (msg.get_srcSystem(), msg.get_srcComponent())
            if requester not in self._reset_requesters:
                self._reset_requesters.append(requester)
        return [ack] + (cmd.replies if result == ACCEPTED else [])

    def _result(self, refused: str | None) -> int:
        if refused:
            self.vehicle.refuse(refused)
            return DENIED
        return ACCEPTED

    def _deny(self, reason: str) -> int:
        """DENIED, with ``reason`` as a STATUSTEXT (WARNING)."""
        self.vehicle.refuse(reason)
        return DENIED

    def _reply(self, cmd: Command, messages: list) -> int:
        cmd.replies.extend(messages)
        return ACCEPTED

    def _arm_disarm(self, c: Command) -> int:
        if c.p(1) not in (0.0, 1.0):
            return self._deny(f"Arm/disarm denied: param1 {c.p(1):g} is not 0 or 1")
        force = c.p(2) in ARM_FORCE_MAGIC
        return self._result(self.vehicle.arm(force=force) if c.p(1) == 1.0 else
                            self.vehicle.disarm(force=force))

    def _takeoff(self, c: Command) -> int:
        """Altitude: NaN -> MIS_TAKEOFF_ALT; above home AMSL + 1 m -> AMSL (QGroundControl);
        else relative to home (MAVProxy, MAVSDK generic) (gcs-expectations.md §9.3).
        COMMAND_INT in MAV_FRAME_LOCAL_NED: z is the local down, so the climb is to -z above
        the local origin (home.down_m - z above home)."""
        z = c.p(7)
        if math.isinf(z):
            return self._deny("Takeoff denied: altitude is infinite")   # NaN: the default altitude
        home_alt = self.vehicle.home[2]
        if c.is_int and c.frame == mav.MAV_FRAME_LOCAL_NED:
            relative = self.vehicle.navigator.home.down_m - z
        elif c.is_int and c.frame in GLOBAL_RELATIVE:
            relative = z
        elif c.is_int and c.frame in GLOBAL_AMSL or (math.isfinite(z) and z > home_alt + 1.0):
            relative = z - home_alt
        else:
            relative = z
        if math.isfinite(relative) and not 0.0 < relative <= 1000.0:
            return self._deny(f"Takeoff denied: {relative:g} m above home is not in (0, 1000] m")
        return self._result(self.vehicle.takeoff(relative if math.isfinite(relative) else None))

    def _pause_continue(self, c: Command) -> int:
        if c.p(1) == 0.0:
            return self._result(self.vehicle.set_mode(FlightMode.HOLD))
        if c.p(1) == 1.0:
            return self._result(self.vehicle.set_mode(FlightMode.MISSION))
        return self._deny(f"Pause/continue denied: param1 {c.p(1):g} is not 0 or 1")

    def _reposition(self, c: Command) -> int:
        """DO_REPOSITION: COMMAND_INT frames 0/5 AMSL, 3/6 relative; COMMAND_LONG p5/p6 lat/lon
        in degrees, p7 AMSL; NaN keeps the current value; p4 yaw in rad (NaN keeps)."""
        lat, lon, alt = c.p(5), c.p(6), c.p(7)
        if any(math.isinf(v) for v in (lat, lon, alt, c.p(4))):
            return self._deny("Reposition denied: infinite coordinate")   # NaN keeps the value
        if c.is_int:
            lat, lon = lat * 1e-7, lon * 1e-7
            if (lat, lon) == (0.0, 0.0):
                lat = lon = math.nan
            if c.frame in GLOBAL_RELATIVE and math.isfinite(alt):
                alt += self.vehicle.home[2]
            elif c.frame not in GLOBAL_AMSL | GLOBAL_RELATIVE:
                return UNSUPPORTED
        if (math.isfinite(lat) and not -90 <= lat <= 90) or (math.isfinite(lon) and not -180 <= lon <= 180):
            return self._deny(f"Reposition denied: {lat:g}, {lon:g} is not a latitude and longitude")
        north, east, down = geodetic_to_ned(lat, lon, alt, self.vehicle.origin)
        yaw = c.p(4) if math.isfinite(c.p(4)) else None
        return self._result(self.vehicle.reposition(north, east, down, yaw))

    def _do_set_mode(self, c: Command) -> int:
        """p2 main mode, p3 sub mode (PX4 layout); p1's armed bit is ignored. A p2 above
        0xFFFF is taken as an already packed custom_mode."""
        main, sub = c.p(2), c.p(3)
        if not math.isfinite(main):
            return self._deny("Set mode denied: main mode is not finite")
        if main > 0xFFFF:
            mode = mode_from_custom_mode(int(main))
        else:
            mode = mode_from_px4(int(main), int(sub) if math.isfinite(sub) else 0)
        if mode is None:
            return self._deny(f"Set mode denied: mode {main:g}/{sub:g} not supported")
        return self._result(self.vehicle.set_mode(mode))

    def _set_standard_mode(self, c: Command) -> int:
        mode = mode_from_standard(int(c.p(1))) if math.isfinite(c.p(1)) else None
        if mode is None:
            return self._deny(f"Standard mode {c.p(1):g} not supported")
        return self._result(self.vehicle.set_mode(mode))

    def _change_speed(self, c: Command) -> int:
        """param2: the speed (m/s); -1 no change, -2 back to MPC_XY_CRUISE (PX4)."""
        speed = c.p(2)
        if speed == -1.0:
            return ACCEPTED
        if speed == -2.0 or (math.isfinite(speed) and speed > 0.0):
            return self._result(self.vehicle.set_speed(speed))
        return self._deny(f"Change speed denied: {speed:g} m/s")

    def _condition_yaw(self, c: Command) -> int:
        angle, direction, relative = c.p(1), c.p(3), c.p(4)
        if not math.isfinite(angle):
            return self._deny("Yaw denied: angle is not finite")
        yaw = math.radians(angle)
        if relative == 1.0:
            yaw = self.vehicle.yaw_rad + (-yaw if direction == -1.0 else yaw)
        return self._result(self.vehicle.set_yaw(yaw))

    def _set_home(self, c: Command) -> int:
        if c.p(1) == 1.0:
            return self._result(self.vehicle.set_home(None))
        lat, lon, alt = c.p(5), c.p(6), c.p(7)
        if c.is_int:
            lat, lon = lat * 1e-7, lon * 1e-7
        if not (math.isfinite(lat) and math.isfinite(lon) and math.isfinite(alt)
                and -90 <= lat <= 90 and -180 <= lon <= 180):
            return self._deny("Set home denied: not a finite latitude, longitude and altitude")
        return self._result(self.vehicle.set_home((lat, lon, alt)))

    def _mission_start(self, c: Command) -> int:
        first = int(c.p(1)) if math.isfinite(c.p(1)) and c.p(1) >= 0 else None
        return self._result(self.vehicle.start_mission(first))

    def _set_mission_current(self, c: Command) -> int:
        if not math.isfinite(c.p(1)) or c.p(1) < 0:
            return self._deny(f"Set mission current denied: item {c.p(1):g}")
        refused = self.vehicle.set_mission_current(int(c.p(1)))
        if not refused:
            c.replies.extend(self.telemetry.mission_current())
        return self._result(refused)

    def _request_message(self, c: Command) -> int:
        if not math.isfinite(c.p(1)):
            return self._deny("Request message denied: message id is not finite")
        msgid = int(c.p(1))
        if msgid == mav.MAVLINK_MSG_ID_AVAILABLE_MODES:
            index = int(c.p(2)) if math.isfinite(c.p(2)) else 0
            messages = self.telemetry.available_modes(index)
            return self._reply(c, messages) if messages else self._deny(f"No available mode {index}")
        entry = mav.mavlink_map.get(msgid)
        builder = self._builders.get(entry.msgname) if entry is not None else None
        if builder is None:
            return UNSUPPORTED
        return self._reply(c, builder())

    def _set_message_interval(self, c: Command) -> int:
        if not (math.isfinite(c.p(1)) and math.isfinite(c.p(2))):
            return self._deny("Message interval denied: not finite")
        entry = mav.mavlink_map.get(int(c.p(1)))
        if entry is None or entry.msgname not in self.scheduler.streams:
            return UNSUPPORTED
        interval = int(c.p(2))
        if interval < -1:
            return self._deny(f"Message interval denied: {interval} us")
        self.scheduler.set_interval(entry.msgname, interval)
        return ACCEPTED

    def _inject_failure(self, c: Command) -> int:
        """MAV_CMD_INJECT_FAILURE: DENIED while SYS_FAILURE_EN is 0 (PX4's answer: MAVSDK reports
        it disabled), UNSUPPORTED for a combination nobody models, else ACCEPTED (forwarded to
        the simulator, or the autopilot's own RC and MAVLink signals)."""
        failure = injection.parse(c.p(1), c.p(2), c.p(3))
        if failure is None:
            return DENIED
        verdict = self.vehicle.inject_failure(failure)
        return {Verdict.ACCEPTED: ACCEPTED, Verdict.DENIED: DENIED}.get(verdict, UNSUPPORTED)

    def _reset(self, c: Command) -> int:
        """MAV_CMD_SECTORPILOT_RESET (the dialect's; docs/sitl.md, Reset): DENIED while armed or
        for a pose off the ground; param5 1: the parameters back to their start values too;
        else IN_PROGRESS now and, once the simulator has reset,
        the final ACK (:meth:`reset_done`)."""
        pose = reset_pose(c.p(1), c.p(2), c.p(3), c.p(4))
        if isinstance(pose, str):
            return self._deny(pose)
        restore = c.p(5)
        if not (math.isnan(restore) or restore in (0.0, 1.0)):
            return self._deny(f"Reset denied: param5 {restore:g} is not 0 or 1 (restore the parameters)")
        refused = self.vehicle.request_reset(pose, restore_params=restore == 1.0)
        return self._deny(refused) if refused else IN_PROGRESS

    def reset_done(self, result: int) -> list:
        """The final COMMAND_ACK of the reset (ACCEPTED, or FAILED if the simulator refused it)
        to every ground station that asked for it."""
        requesters, self._reset_requesters = self._reset_requesters, []
        final = ACCEPTED if result == ACCEPTED else FAILED
        return [mav.MAVLink_command_ack_message(mav.MAV_CMD_SECTORPILOT_RESET, final, 100, 0, *who)
                for who in requesters]

    def _autopilot_capabilities(self, c: Command) -> int:
        if c.p(1) != 1.0:
            return self._deny(f"Capabilities request denied: param1 {c.p(1):g} is not 1")
        return self._reply(c, self.telemetry.autopilot_version())

    # -- links --------------------------------------------------------------------------------
    def on_HEARTBEAT(self, msg) -> list:
        """A ground station's heartbeat (MAV_TYPE_GCS, any system) keeps the GCS link alive."""
        if msg.type == mav.MAV_TYPE_GCS:
            self.vehicle.gcs_heartbeat()
        return []

    # -- modes --------------------------------------------------------------------------------
    def on_SET_MODE(self, msg) -> list:
        """The legacy message QGroundControl uses: custom_mode carries the PX4 mode."""
        if msg.target_system not in (0, self.sysid):
            return []
        mode = mode_from_custom_mode(msg.custom_mode)
        if mode is None:
            self.vehicle.refuse(f"Mode 0x{msg.custom_mode:08x} not supported")
        else:
            self._result(self.vehicle.set_mode(mode))
        return self.telemetry.heartbeat()

    # -- offboard -----------------------------------------------------------------------------
    def on_SET_POSITION_TARGET_LOCAL_NED(self, msg) -> list:
        if not self._for_us(msg):
            return []
        sp = self._offboard(msg.type_mask, (msg.x, msg.y, msg.z), (msg.vx, msg.vy, msg.vz),
                            msg.yaw, msg.yaw_rate, msg.coordinate_frame)
        return self._offboard_result(sp)

    def on_SET_POSITION_TARGET_GLOBAL_INT(self, msg) -> list:
        if not self._for_us(msg):
            return []
        position = None
        if not msg.type_mask & POS_IGNORE:
            alt = msg.alt
            if msg.coordinate_frame in GLOBAL_RELATIVE:
                alt += self.vehicle.home[2]
            elif msg.coordinate_frame not in GLOBAL_AMSL:
                return []
            position = geodetic_to_ned(msg.lat_int * 1e-7, msg.lon_int * 1e-7, alt, self.vehicle.origin)
        sp = self._offboard(msg.type_mask | (POS_IGNORE if position is None else 0), position or (0, 0, 0),
                            (msg.vx, msg.vy, msg.vz), msg.yaw, msg.yaw_rate, mav.MAV_FRAME_LOCAL_NED)
        return self._offboard_result(sp)

    @staticmethod
    def _offboard(mask, position, velocity, yaw, yaw_rate, frame) -> OffboardSetpoint:
        return OffboardSetpoint(
            position_ned_m=None if mask & POS_IGNORE else tuple(float(v) for v in position),
            velocity_ned_m_s=None if mask & VEL_IGNORE else tuple(float(v) for v in velocity),
            yaw_rad=None if mask & YAW_IGNORE or not math.isfinite(yaw) else float(yaw),
            yaw_rate_rad_s=None if mask & YAW_RATE_IGNORE or not math.isfinite(yaw_rate) else float(yaw_rate),
            frame=int(frame))

    def _offboard_result(self, sp: OffboardSetpoint) -> list:
        self.vehicle.offboard_setpoint(sp)          # refused setpoints become a STATUSTEXT
        return []

    def on_SET_ATTITUDE_TARGET(self, msg) -> list:
        """PX4's type_mask semantics: the attitude (q, NED to body FRD) unless ignored, else
        the body rates if roll and pitch rates are given (an ignored yaw rate is 0); the
        throttle is the normalised collective thrust, 0 when ignored (as PX4). A body yaw rate
        given with an attitude is not used (no feed-forward); thrust_body, an extension the
        dialect does not carry, is not read."""
        if not self._for_us(msg):
            return []
        mask = msg.type_mask
        thrust = 0.0 if mask & THROTTLE_IGNORE else float(msg.thrust)
        attitude = rates = None
        if not mask & ATTITUDE_IGNORE:
            w, x, y, z = (float(v) for v in msg.q)
            norm = math.sqrt(w * w + x * x + y * y + z * z)
            attitude = quaternion_to_euler(w / norm, x / norm, y / norm, z / norm) if norm > 0.0 else (
                math.nan,) * 3
        elif not mask & (ROLL_RATE_IGNORE | PITCH_RATE_IGNORE):
            yaw_rate = 0.0 if mask & YAW_RATE_IGNORE_ATT else float(msg.body_yaw_rate)
            rates = (float(msg.body_roll_rate), float(msg.body_pitch_rate), yaw_rate)
        else:
            self.vehicle.refuse("Offboard attitude setpoint ignores attitude and body rates")
            return []
        return self._offboard_result(OffboardSetpoint(attitude_rad=attitude, body_rates_frd_rad_s=rates,
                                                      thrust=thrust))

    # -- sticks -------------------------------------------------------------------------------
    def on_MANUAL_CONTROL(self, msg) -> list:
        """Stick input from any ground station (QGroundControl's joystick, MAVSDK ManualControl)
        addressed to us or to all (target 0), as PX4's receiver takes it."""
        if msg.target not in (0, self.sysid):
            return []
        self.vehicle.manual_control(int(msg.x), int(msg.y), int(msg.z), int(msg.r))
        return []

    # -- parameters and missions ------------------------------------------------------------------
    def on_PARAM_REQUEST_LIST(self, msg) -> list:
        return self.params.handle(msg) if self.params else []

    on_PARAM_REQUEST_READ = on_PARAM_SET = on_PARAM_REQUEST_LIST

    def _mission(self, msg) -> list:
        return self.missions.handle(msg, self.now_wall_s()) if self.missions else []

    on_MISSION_COUNT = on_MISSION_ITEM_INT = on_MISSION_ITEM = on_MISSION_REQUEST_LIST = _mission
    on_MISSION_REQUEST_INT = on_MISSION_REQUEST = on_MISSION_ACK = on_MISSION_CLEAR_ALL = _mission
    on_MISSION_SET_CURRENT = _mission

    # -- small protocol courtesies ------------------------------------------------------------------
    def on_FILE_TRANSFER_PROTOCOL(self, msg) -> list:
        """No MAVLink FTP: NAK FileNotFound, so MAVProxy falls back to PARAM_REQUEST_LIST at once."""
        if not self._for_us(msg) or len(msg.payload) < 12:
            return []
        p = bytes(msg.payload)
        seq = (int.from_bytes(p[0:2], "little") + 1) & 0xFFFF
        session, opcode = p[2], p[3]
        reply = bytearray(251)
        reply[0:2] = seq.to_bytes(2, "little")
        reply[2], reply[3], reply[4], reply[5] = session, FTP_NAK, 1, opcode
        reply[12] = FTP_FILE_NOT_FOUND
        return [mav.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                           list(reply))]

    def on_PING(self, msg) -> list:
        if msg.target_system != 0 or msg.target_component != 0:
            return []
        return [mav.MAVLink_ping_message(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent())]


def _command_name(command: int) -> str:
    """MAV_CMD_X's X, or the number."""
    entry = mav.enums["MAV_CMD"].get(command)
    return entry.name.removeprefix("MAV_CMD_") if entry is not None else f"Command {command}"
