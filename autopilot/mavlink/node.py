"""The autopilot process: the simulator link, the ground-station links, one loop.

Single-threaded: ``select`` on every socket. A sensor datagram from the
simulator drives one control step (lockstep: the autopilot's clock *is* the
simulation time in the datagram): the answer goes out first, always (a state the
state source cannot trust in part still gets an answer), then the telemetry due at
that time, queued per link and sent together when the loop turns. What the vehicle
has for the simulator (injected failures, SIM_* parameters, a reset) goes out on the HIL
link after the step or message that queued it; the simulator's answer to a reset resets
the vehicle (docs/sitl.md, Reset without restart). With
``busy_poll_s`` the simulator socket is polled between steps instead (the
simulator on another core answers within microseconds at ``--speed max``), and
the ground-station sockets are read and the queued telemetry sent every
:data:`GCS_POLL_S` of wall time. The wall clock is used only for that, to
notice that the simulator went silent, to keep a 1 Hz heartbeat going
meanwhile, and to flush the log.
"""

from __future__ import annotations

import math
import select
import socket
import time
from time import perf_counter
from dataclasses import dataclass, field
from pathlib import Path

from mavkit import sim_params
from mavkit.frames import FrameDecoder, FrameEncoder
from mavkit.geo import PX4_SITL_HOME
from mavkit.reset import MAV_CMD_SECTORPILOT_RESET, ResetPose

from ..commander import Failure
from ..commander.failures import UNIT_MAVLINK_SIGNAL
from ..navigator.events import (LandedStateChanged, MissionCurrentChanged, MissionItemReached,
                                ModeChanged)
from ..state_source import EstimatorSource, GroundTruthSource
from ..vehicle import Vehicle
from .dialect import mavlink as mav
from .handlers import GcsHandlers
from .links import Address, TlogWriter, UdpLink
from .mission_protocol import MissionProtocol, MissionStore
from .param_protocol import ParamProtocol
from .signing import Signing
from .telemetry import (DEFAULT_RATES_HZ, LOG_RATES_HZ, ON_REQUEST, Scheduler, VehicleTelemetry,
                        statustext)
from .translate import actuator_controls, battery_reading

LOCKSTEP_FLAG = 1
_TRUTH = mav.MAVLink_hil_state_quaternion_message
"""The simulator's truth (or, without ODOMETRY, the state message flown on ground truth)."""
SIM_SYSID, SIM_COMPID = 1, mav.MAV_COMP_ID_SYSTEM_CONTROL
SENSOR_TIMEOUT_S = 1.0
FALLBACK_PERIOD_S = 1.0
ESTIMATOR_EVENTS_PERIOD_US = 500_000
"""How often (simulation time) the estimator's status is looked at for STATUSTEXT news."""
RESET_RESEND_S = 0.5
"""Wall time after which a reset the simulator has not answered is sent to it again (the
HIL link is UDP; a repeated reset at the same pose changes nothing more)."""
GCS_POLL_S = 0.005
"""While busy polling the simulator: wall time between looks at the ground-station sockets
and sends of the queued telemetry (in full datagrams meanwhile). Each datagram wakes a
ground station, and on the same machine its wake-ups take the CPU from the two polling
processes: measured, 1 ms gave 80-86x, 5 ms 90-105x for the Hummingbird."""


@dataclass
class NodeConfig:
    hil_address: Address
    links: list[tuple[str, Address, Address | None]]    # (name, local, remote)
    sysid: int = 1
    compid: int = 1
    home: tuple[float, float, float] = PX4_SITL_HOME
    log_dir: Path | None = None
    instance: int = 0
    sensor_timeout_s: float = SENSOR_TIMEOUT_S
    identity: str = "px4"                                # or "generic" (MAV_AUTOPILOT_GENERIC)
    telemetry_rates_hz: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_RATES_HZ))
    busy_poll_s: float = 0.0                             # poll the simulator socket this long before select
    signing_key: Path | None = None                      # key file (docs/security.md)
    signing: dict[str, str] = field(default_factory=dict)   # link name -> require | accept | off (default)
    telemetry_clock: str = "sim"                         # sim | wall | auto (docs/sitl.md, Telemetry clock)

    @property
    def autopilot_type(self) -> int:
        return mav.MAV_AUTOPILOT_PX4 if self.identity == "px4" else mav.MAV_AUTOPILOT_GENERIC


class HilLink:
    """The simulator link: our ephemeral UDP port, talking to the simulator's."""

    def __init__(self, sim_address: Address, sysid: int, compid: int):
        self.sim_address = sim_address
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.sock.bind(("127.0.0.1" if sim_address[0] in ("127.0.0.1", "localhost") else "0.0.0.0", 0))
        self.sock.connect(sim_address)      # the kernel drops datagrams from anyone else
        self.packer = mav.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.encoder = FrameEncoder(sysid, compid)
        fallback = mav.MAVLink(None)
        fallback.robust_parsing = True
        self.decoder = FrameDecoder(
            [mav.MAVLink_odometry_message], fallback,
            lazy=[mav.MAVLink_hil_sensor_message, mav.MAVLink_hil_gps_message,
                  mav.MAVLink_hil_state_quaternion_message, mav.MAVLink_battery_status_message])
        self.params_sent: dict[str, float | int] = {}

    def send(self, msg) -> None:
        self._sendto(msg.pack(self.packer))

    def send_failure(self, failure: Failure) -> None:
        """MAV_CMD_INJECT_FAILURE to the simulator (docs/hil-link.md)."""
        self.send(mav.MAVLink_command_long_message(SIM_SYSID, SIM_COMPID, mav.MAV_CMD_INJECT_FAILURE, 0,
                                                   failure.unit, failure.type, failure.instance,
                                                   0, 0, 0, 0))

    def send_reset(self, pose: ResetPose) -> None:
        """MAV_CMD_SECTORPILOT_RESET to the simulator (docs/hil-link.md, Reset); yaw in degrees."""
        self.send(mav.MAVLink_command_long_message(SIM_SYSID, SIM_COMPID, MAV_CMD_SECTORPILOT_RESET, 0,
                                                   pose.north_m, pose.east_m, pose.down_m,
                                                   math.degrees(pose.yaw_rad), 0, 0, 0))

    def send_param(self, name: str, value: float | int) -> None:
        """PARAM_SET of a simulator parameter, target 0/0, its value as the simulator reads
        it (``mavkit.sim_params.encode``: INT32 byte-wise, as PX4)."""
        param = sim_params.BY_NAME[name]
        self.send(mav.MAVLink_param_set_message(0, 0, name.encode(), sim_params.encode(param, value),
                                                param.param_type))
        self.params_sent[name] = value

    def send_controls(self, time_us: int, controls: list[float], mode: int) -> None:
        """HIL_ACTUATOR_CONTROLS answering ``time_us``, flagged lockstep."""
        self._sendto(self.encoder.frame(mav.MAVLink_hil_actuator_controls_message, time_us,
                                        LOCKSTEP_FLAG, *controls, mode))

    def _sendto(self, frame: bytes) -> None:
        try:
            self.sock.send(frame)
        except OSError:
            pass                # the simulator is not there (yet)

    def heartbeat(self) -> None:
        self.send(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_PX4, 0, 0,
                                                mav.MAV_STATE_STANDBY, 3))

    def receive(self) -> list:
        messages = []
        while True:
            try:
                data = self.sock.recv(65535)
            except (BlockingIOError, InterruptedError):
                return messages
            except OSError:
                continue
            messages.extend(self.decoder.decode(data))

    def close(self) -> None:
        self.sock.close()


class AutopilotNode:
    """The autopilot process's loop around one :class:`~autopilot.vehicle.Vehicle`.

    Owns the simulator link (lockstep: each sensor datagram is one control step,
    answered at once), the ground-station links, the telemetry scheduler, the parameter
    and mission protocols, and the .tlog. :meth:`run` serves them until ``running`` is
    cleared (SIGINT/SIGTERM); nothing a client sends can stop it.
    """

    def __init__(self, vehicle: Vehicle, config: NodeConfig):
        self.vehicle = vehicle
        self.config = config
        self.hil = HilLink(config.hil_address, config.sysid, config.compid)
        self.signing = Signing(config.signing_key)
        self.links = [UdpLink(name, local, remote, self.signing.link(
            name, config.signing.get(name, "off"), local[0], config.sysid, config.compid))
            for name, local, remote in config.links]
        self.packer = mav.MAVLink(None, srcSystem=config.sysid, srcComponent=config.compid)
        # what goes to the .tlog alone (held back by the wall cap, or logged unasked: the truth
        # and the estimate) has a sequence of its own, so that the links' sequence has no gaps
        # (clients count gaps as lost frames)
        self.log_packer = mav.MAVLink(None, srcSystem=config.sysid, srcComponent=config.compid)
        self.telemetry = VehicleTelemetry(vehicle, config.autopilot_type, self.hil.decoder.latest,
                                          logging=config.log_dir is not None,
                                          truth=lambda: self.hil.decoder.latest(_TRUTH))
        self.scheduler = self._scheduler()
        self.log_scheduler = self._log_scheduler()
        self.source = GroundTruthSource()
        self.estimate_source = EstimatorSource(lambda: vehicle.estimator, config.home)
        self._sensor_frames = self._gps_frames = self._truth_frames = 0
        self._ready_announced = False
        self._estimator_events_us = 0
        params = ParamProtocol(vehicle.params, config.sysid, config.compid, config.identity,
                               guard=vehicle.gain_guard, on_change=self._param_changed,
                               lock=vehicle.param_lock)
        missions = MissionProtocol(config.sysid, config.compid, vehicle.set_mission,
                                   lambda: vehicle.mission_items, vehicle.set_mission_current,
                                   mission_state=lambda: vehicle.mission_progress()[2],
                                   fence=MissionStore(vehicle.set_fence, lambda: vehicle.geofence.items),
                                   rally=MissionStore(vehicle.set_rally_points,
                                                      lambda: vehicle.navigator.rally_points))
        self.handlers = GcsHandlers(vehicle, config.sysid, config.compid, self.telemetry,
                                    self.scheduler, params, missions, time.monotonic)
        self.tlog = self._open_tlog()
        self.running = True
        self._statustext_id = 0
        self._last_sensor_wall = None
        self._last_fallback_wall = 0.0
        self._last_flush_wall = time.monotonic()
        self._epoch_us = int(time.time() * 1e6)
        self._Tmax_N = vehicle.config.Tmax_N
        self._battery_frames = 0
        self._failsafe_version = 0
        self._reset_sent_wall: float | None = None

    def _scheduler(self) -> Scheduler:
        builders = self.telemetry.builders()
        s = Scheduler(self.config.telemetry_clock, log_capped=self.config.log_dir is not None)
        for name, rate_hz in self.config.telemetry_rates_hz.items():
            s.add(name, rate_hz, builders[name])
        s.add("SECTOR_STABILITY_STATUS", self.vehicle.params.by_target("sector_rate_hz"), builders[
            "SECTOR_STABILITY_STATUS"])
        for name in ON_REQUEST:                                 # off until asked for
            s.add(name, 0.0, builders[name])
        return s

    def _log_scheduler(self) -> Scheduler:
        """What the .tlog records besides what the links get (LOG_RATES_HZ): the truth and the
        estimate, also when no client asked for them."""
        builders = self.telemetry.builders()
        s = Scheduler()
        for name, rate_hz in LOG_RATES_HZ.items():
            s.add(name, rate_hz, builders[name])
        return s

    def _param_changed(self, name: str, value) -> None:
        self.vehicle.on_param_change(name, value)
        self._param_in_streams(name)

    def _param_in_streams(self, name: str) -> None:
        """What a parameter changes in the telemetry (the vehicle has it in force already:
        a PARAM_SET, or a reset that put it back)."""
        if name == "SEC_RATE_HZ":
            value = self.vehicle.params.get(name)
            stream = self.scheduler.streams["SECTOR_STABILITY_STATUS"]
            stream.default_us = stream.interval_us = int(round(1e6 / value)) if value > 0 else 0

    def _open_tlog(self) -> TlogWriter | None:
        if self.config.log_dir is None:
            return None
        stamp = time.strftime("%Y%m%d-%H%M%S")
        return TlogWriter(Path(self.config.log_dir) / f"sectorpilot-{stamp}-i{self.config.instance}.tlog")

    @property
    def tlog_path(self) -> Path | None:
        return self.tlog.path if self.tlog else None

    # -- output -----------------------------------------------------------------------------
    def _timestamp_us(self) -> int:
        """tlog time: the wall-clock epoch at start plus the simulation time."""
        return self._epoch_us + (self.vehicle.time_us or 0)

    def send(self, messages: list, force: bool = False) -> None:
        """Pack each message once, for every link and the log; a signing link sends its
        signed copy (its own link id, timestamp and sequence). Nothing while a
        MAVLINK_SIGNAL OFF failure is injected, unless ``force`` (the acknowledgement of
        that very command)."""
        if not force and self.vehicle.mavlink_signal_lost:
            return
        packer = self.packer
        for msg in messages:
            frame = msg.pack(packer)
            packer.seq = (packer.seq + 1) & 0xFF
            for link in self.links:
                signing = link.signing
                link.send(signing.sign(frame, msg.crc_extra) if signing.signs else frame)
            if self.tlog:
                self.tlog.write(self._timestamp_us(), frame)

    def _log_only(self, messages: list) -> None:
        """Streamed messages the wall cap held back: to the .tlog only (full simulation-time
        rates in the log), unless the links are silenced (MAVLINK_SIGNAL OFF)."""
        if self.tlog is None or self.vehicle.mavlink_signal_lost:
            return
        packer, stamp = self.log_packer, self._timestamp_us()
        for msg in messages:
            self.tlog.write(stamp, msg.pack(packer))
            packer.seq = (packer.seq + 1) & 0xFF

    def _log_unasked(self, messages: list) -> None:
        """Write to the .tlog alone what the log records unasked (LOG_RATES_HZ: the truth and
        the estimate), unless a link stream of the same message already carries it as often."""
        streams, logged = self.scheduler.streams, self.log_scheduler.streams
        kept = []
        for msg in messages:
            stream = streams.get(msg.get_type())
            if stream is None or not 0 < stream.interval_us <= logged[msg.get_type()].interval_us:
                kept.append(msg)
        self._log_only(kept)

    def _send_events(self) -> None:
        """STATUSTEXT for the vehicle's events; the navigator's events as the messages that
        report them at once (mode, landed state, mission progress)."""
        t = self.telemetry
        for event in self.vehicle.take_nav_events():
            if isinstance(event, ModeChanged):
                self.send(t.heartbeat() + t.current_mode())
            elif isinstance(event, LandedStateChanged):
                self.send(t.extended_sys_state())
            elif isinstance(event, MissionItemReached):
                self.send([mav.MAVLink_mission_item_reached_message(event.seq)])
            elif isinstance(event, MissionCurrentChanged):
                self.send([mav.MAVLink_mission_current_message(event.seq, event.total,
                                                               int(event.mission_state))])
        for event in self.vehicle.take_events() + self.signing.take_events():
            self._statustext_id = self._statustext_id % 65535 + 1
            self.send(statustext(event.severity, event.text, self._statustext_id))

    # -- input ------------------------------------------------------------------------------
    def _on_hil(self) -> None:
        recv, decode = self.hil.sock.recv, self.hil.decoder.decode
        while True:
            try:
                data = recv(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue
            self._on_hil_messages(decode(data))

    def _on_hil_messages(self, messages: list) -> None:
        """One datagram of the simulator (one lockstep step). Flying the estimator, its
        HIL_SENSOR (with the HIL_GPS of the same datagram) drives the control step; on ground
        truth, its state message does: ODOMETRY, else HIL_STATE_QUATERNION. A
        HIL_STATE_QUATERNION next to an ODOMETRY is the truth, kept undecoded for the
        ground-truth stream and the log (``decoder.latest``), never flown."""
        odometry = None
        for msg in messages:
            kind = msg.get_type()
            if kind == "ODOMETRY":
                odometry = msg
            elif kind == "COMMAND_ACK" and msg.command == mav.MAV_CMD_INJECT_FAILURE and msg.result:
                self.vehicle.refuse(f"Simulator refused the failure injection (MAV_RESULT {msg.result})")
            elif kind == "COMMAND_ACK" and msg.command == MAV_CMD_SECTORPILOT_RESET:
                self._reset_answered(msg.result)     # before this datagram's step: at the new pose
        decoder = self.hil.decoder
        sensors, fixes, truths = (decoder.received(mav.MAVLink_hil_sensor_message),
                                  decoder.received(mav.MAVLink_hil_gps_message),
                                  decoder.received(_TRUTH))
        new_sensor, new_fix = sensors != self._sensor_frames, fixes != self._gps_frames
        new_truth = truths != self._truth_frames
        self._sensor_frames, self._gps_frames, self._truth_frames = sensors, fixes, truths
        if self.vehicle.uses_estimator:
            if new_sensor:
                sensor = decoder.latest(mav.MAVLink_hil_sensor_message)
                gps = decoder.latest(mav.MAVLink_hil_gps_message) if new_fix else None
                self._control_step(sensor.time_usec,
                                   self.estimate_source.step(sensor.time_usec, sensor, gps))
        elif odometry is not None:
            self._control_step(odometry.time_usec, self.source.from_odometry(odometry))
        elif new_truth:
            hsq = decoder.latest(_TRUTH)
            self._control_step(hsq.time_usec, self.source.from_hil_state_quaternion(hsq, self.config.home))

    def _reset_answered(self, result: int) -> None:
        """The simulator's answer to a reset: the vehicle resets (:meth:`Vehicle.reset`), every
        stream is sent afresh at the next step, the requesters get their final ACK."""
        if self.vehicle.reset_pending is None:
            return                              # the answer to a re-send
        self._reset_sent_wall = None
        if result == mav.MAV_RESULT_ACCEPTED:
            changed = self.vehicle.reset()
            for name in changed:                # restored parameters: in force, and announced
                self._param_in_streams(name)
            self.scheduler.restore_defaults()   # every stream at its boot rate, sent afresh
            self.send([self.handlers.params.param_value(name) for name in changed])
        else:
            self.vehicle.reset_failed(result)
        self.send(self.handlers.reset_done(result))
        self._send_events()

    def _control_step(self, time_us: int, estimate) -> None:
        """One lockstep step; always answered, whatever the state source could trust."""
        battery = self.hil.decoder.received(mav.MAVLink_battery_status_message)
        if battery != self._battery_frames:
            self._battery_frames = battery
            self.vehicle.battery_status(time_us, battery_reading(
                self.hil.decoder.latest(mav.MAVLink_battery_status_message)))
        restarted = self.vehicle.time_us is not None and time_us < self.vehicle.time_us
        thrust = self.vehicle.control(time_us, estimate.state, estimate.valid)
        if self._last_sensor_wall is None:
            # one line for the launcher: from now on the vehicle is armable
            print(f"autopilot: simulator data from t = {time_us * 1e-6:.3f} s", flush=True)
            self.vehicle.push_sim_params()
        self._last_sensor_wall = time.monotonic()
        if not self._ready_announced and (not self.vehicle.uses_estimator or self.vehicle.estimator.ready):
            # the launcher's "ready": arming is not refused for the estimate any more
            self._ready_announced = True
            source = "estimator" if self.vehicle.uses_estimator else "ground truth"
            print(f"autopilot: ready to arm at t = {time_us * 1e-6:.3f} s (state source {source})",
                  flush=True)
        mode = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
            mav.MAV_MODE_FLAG_SAFETY_ARMED if self.vehicle.armed else 0)
        self.hil.send_controls(time_us, actuator_controls(thrust, self._Tmax_N), mode)
        self.vehicle.finish_step()
        if restarted:
            self.scheduler.reset()
            self.log_scheduler.reset()
            self._estimator_events_us = 0
        if self.vehicle.uses_estimator and time_us >= self._estimator_events_us:
            self._estimator_events_us = time_us + ESTIMATOR_EVENTS_PERIOD_US
            self.vehicle.events += self.vehicle.estimator_events.update(self.vehicle.estimator.status())
        send, logged = self.scheduler.due_split(time_us)
        self.send(send)
        if logged:
            self._log_only(logged)
        if self.tlog:
            self._log_unasked(self.log_scheduler.due(time_us))
        version = self.vehicle.commander.version
        if version != self._failsafe_version:
            self._failsafe_version = version
            self.send(self.telemetry.failsafe_status())
        self._send_events()
        if self.vehicle.world_messages:
            self._send_world()

    def _send_world(self) -> None:
        """What the vehicle queued for the simulator, in order."""
        for item in self.vehicle.take_world_messages():
            if isinstance(item, Failure):
                self.hil.send_failure(item)
            elif isinstance(item, ResetPose):
                self.hil.send_reset(item)
                self._reset_sent_wall = time.monotonic()
            else:
                self.hil.send_param(*item)

    def _on_gcs(self, link: UdpLink) -> None:
        for msg in link.receive():
            silent = self.vehicle.mavlink_signal_lost
            if silent and not _restores_mavlink_signal(msg):
                continue                # MAVLINK_SIGNAL OFF: the ground-station links hear nothing
            if msg.get_msgId() == mav.MAVLINK_MSG_ID_SETUP_SIGNING:
                self.signing.setup(link.signing, msg)       # never logged: it holds a key
                continue
            if self.tlog:
                self.tlog.write(self._timestamp_us(), bytes(msg.get_msgbuf()))
            self.send(self.handlers.handle(msg), force=not silent)
        self._send_events()
        if self.vehicle.world_messages:
            self._send_world()

    # -- wall-clock housekeeping --------------------------------------------------------------
    def _housekeeping(self) -> None:
        now = time.monotonic()
        silent = self._last_sensor_wall is None or now - self._last_sensor_wall > self.config.sensor_timeout_s
        if silent:
            if self._last_sensor_wall is not None:
                self.vehicle.sensors_lost()
            if now - self._last_fallback_wall >= FALLBACK_PERIOD_S:
                self._last_fallback_wall = now
                self.hil.heartbeat()
                self.send(self.telemetry.heartbeat() + self.telemetry.sys_status())
            self._send_events()
        pending = self.vehicle.reset_pending
        if pending is not None and self._reset_sent_wall is not None and now - self._reset_sent_wall >= RESET_RESEND_S:
            self.hil.send_reset(pending)
            self._reset_sent_wall = now
        self.send(self.handlers.poll())
        self.signing.tick(now)
        self.send(self.signing.report(now, self.telemetry.time_boot_ms))
        if self.tlog and now - self._last_flush_wall >= 0.5:
            self.tlog.flush()
            self._last_flush_wall = now

    def _busy_serve(self) -> bool:
        """Serve simulator datagrams, polling for each up to ``busy_poll_s``, for at most
        :data:`GCS_POLL_S` of wall time. True if it stopped on that cadence, False if the
        simulator stayed quiet for a whole poll window (then the caller blocks)."""
        recv, decode, window = self.hil.sock.recv, self.hil.decoder.decode, self.config.busy_poll_s
        start = deadline = perf_counter()
        deadline += window
        while self.running:
            try:
                data = recv(65535)
            except OSError:     # nothing yet (BlockingIOError), or an ICMP error of a send
                if perf_counter() >= deadline:
                    return False
                continue
            self._on_hil_messages(decode(data))
            now = perf_counter()
            if now - start >= GCS_POLL_S:
                return True
            deadline = now + window
        return True

    def run(self) -> None:
        sockets = {self.hil.sock: None, **{link.sock: link for link in self.links}}
        self.hil.heartbeat()
        try:
            while self.running:
                busy = self.config.busy_poll_s > 0.0 and self._busy_serve()
                ready, _, _ = select.select(list(sockets), [], [], 0.0 if busy else 0.2)
                for sock in ready:
                    link = sockets[sock]
                    if link is None:
                        self._on_hil()
                    else:
                        self._on_gcs(link)
                self._housekeeping()
                for link in self.links:
                    link.flush()
        finally:
            self.close()

    def close(self) -> None:
        self.hil.close()
        for link in self.links:
            link.close()
        self.signing.close()
        if self.tlog:
            self.tlog.close()


def _restores_mavlink_signal(msg) -> bool:
    """MAV_CMD_INJECT_FAILURE of FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL: the one message a silenced
    link still hears (so that FAILURE_TYPE_OK can restore it)."""
    return (msg.get_type() == "COMMAND_LONG" and msg.command == mav.MAV_CMD_INJECT_FAILURE
            and msg.param1 == UNIT_MAVLINK_SIGNAL)
