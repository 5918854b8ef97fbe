"""Flying with sticks and attitude setpoints, with the real clients, on free ports.

* MAVSDK 4.x (``mavsdk.asyncio``) ManualControl, as PX4's ``test_multicopter_manual``
  flies it: sticks streamed, ``start_position_control``, take off with the throttle, push
  forward, centre; what it put on the wire is read back from the vehicle's .tlog.
* pymavlink as QGroundControl with its virtual joystick: 255/190, a GCS heartbeat at
  1 Hz, SET_MODE, MANUAL_CONTROL every 40 ms (25 Hz) with z in 0..1000 (centre 500).
* MAVSDK 4.x Offboard ``set_attitude`` / ``set_attitude_rate`` (SET_ATTITUDE_TARGET).

Every check of where the vehicle went is on the simulator's true trajectory
(``SitlOptions(record=...)``); phases are marked with the vehicle's time_boot_ms (the
simulation time). The sticks are sent at a wall-clock rate while COM_RC_LOSS_T counts
simulation time, so the tests raise it to RC_LOSS_T_S (as PX4 advises for COM_DL_LOSS_T
at a speed-up): a loaded machine's pause in the client must not read as a lost stick.
"""

from __future__ import annotations

import asyncio
import bisect
import math
import time

from pymavlink import mavutil

from .common import ESTIMATE_SPREAD_H_M, ESTIMATE_SPREAD_V_M, ESTIMATE_TILT_DEG, M
from .mavsdk_support import eventually, native_system, read_record, run

SPEED = "4"
RC_LOSS_T_S = 3.0
FLOW_TIMEOUT_S = 240.0


def start(start_sitl, tmp_path, **options):
    """A vehicle of its own (for a test that reads its .tlog): (sitl, endpoints, record)."""
    record = tmp_path / "truth.csv"
    sitl, ep = start_sitl(speed=SPEED, record=record, **options)
    return sitl, ep, record


def start_shared(shared_sitl):
    """The session's shared vehicle at SPEED, reset: (handle, endpoints)."""
    sitl = shared_sitl(speed=SPEED)
    return sitl, sitl.endpoints


class Truth:
    """The simulator's record, looked up by simulation time."""

    def __init__(self, rows):
        self.rows = rows
        self.t = [r["t"] for r in self.rows]

    def at(self, t_s: float) -> dict:
        return self.rows[min(bisect.bisect_left(self.t, t_s), len(self.rows) - 1)]

    def between(self, t0_s: float, t1_s: float) -> list[dict]:
        return self.rows[bisect.bisect_left(self.t, t0_s):bisect.bisect_left(self.t, t1_s)]


def expo_deadzone(stick: float, e: float = 0.6, dz: float = 0.1) -> float:
    """PX4's math::expo_deadzone with the default MPC_*_EXPO and MPC_HOLD_DZ."""
    x = 0.0 if abs(stick) <= dz else (stick - math.copysign(dz, stick)) / (1.0 - dz)
    return (1.0 - e) * x + e * x ** 3


# =========================================================================== MAVSDK ManualControl

class MavsdkSticks:
    """``set_manual_control_input`` streamed at 20 Hz from a task, as the MAVSDK examples do."""

    def __init__(self, manual_control):
        self.mc, self.value, self.running = manual_control, (0.0, 0.0, 0.5, 0.0), True
        self.task = asyncio.ensure_future(self._send())

    async def _send(self):
        while self.running:
            await self.mc.set_manual_control_input(*self.value)
            await asyncio.sleep(0.05)

    async def stop(self):
        self.running = False
        await self.task


async def sim_time_s(telemetry) -> float:
    """The vehicle's time of its latest attitude (time_boot_ms: the simulation time)."""
    return (await telemetry.attitude_euler()).timestamp_us * 1e-6


async def until_sim(telemetry, t_s: float, timeout_s: float = 60.0) -> float:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        now = await sim_time_s(telemetry)
        if now >= t_s:
            return now
        await asyncio.sleep(0.02)
    raise AssertionError(f"simulation time {t_s:.1f} s not reached within {timeout_s} s")


def test_mavsdk_manual_control_position_mode_moves_north_and_stops(start_sitl, tmp_path):
    sitl, ep, record = start(start_sitl, tmp_path, log_dir=tmp_path)
    marks = {}

    async def flow():
        from mavsdk.asyncio.plugins.action import ActionAsync
        from mavsdk.asyncio.plugins.manual_control import ManualControlAsync
        from mavsdk.asyncio.plugins.param import ParamAsync
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
        async with native_system(ep.api_url) as system:
            telemetry, action = TelemetryAsync(system), ActionAsync(system)
            await ParamAsync(system).set_param_float("COM_RC_LOSS_T", RC_LOSS_T_S)
            async for health in telemetry.subscribe_health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    break
            sticks = MavsdkSticks(ManualControlAsync(system))
            await asyncio.sleep(0.3)
            await sticks.mc.start_position_control()

            async def in_position_mode():
                return (await telemetry.flight_mode()).name == "POSCTL"
            await eventually(in_position_mode, 5.0, "Position mode")
            await action.arm()
            sticks.value = (0.0, 0.0, 1.0, 0.0)                  # full throttle: take off
            t = await sim_time_s(telemetry)
            marks["climb"] = t
            await until_sim(telemetry, t + 3.0)
            sticks.value = (0.0, 0.0, 0.5, 0.0)                  # centred: hold
            marks["push"] = t = await until_sim(telemetry, t + 3.0 + 15.0)
            sticks.value = (1.0, 0.0, 0.5, 0.0)                  # full forward for 3 s
            marks["release"] = t = await until_sim(telemetry, t + 3.0)
            sticks.value = (0.0, 0.0, 0.5, 0.0)
            marks["stopped"] = t = await until_sim(telemetry, t + 25.0)
            marks["held"] = t = await until_sim(telemetry, t + 5.0)
            sticks.value = (0.0, 0.0, 0.0, 0.0)                  # throttle down: land
            deadline = time.monotonic() + 60.0
            while await telemetry.armed() and time.monotonic() < deadline:
                await asyncio.sleep(0.1)
            assert not await telemetry.armed(), "not disarmed after landing with the throttle"
            await sticks.stop()

    run(flow(), FLOW_TIMEOUT_S)
    sitl.stop()
    truth = Truth(read_record(record))
    push, release, stopped, held = (truth.at(marks[k]) for k in ("push", "release", "stopped", "held"))
    assert -push["down"] > 4.0, f"took off only to {-push['down']:.2f} m"
    assert release["vn"] > 1.5 and release["north"] - push["north"] > 2.0, release
    assert stopped["north"] - push["north"] > 6.0                 # 3 s at up to MPC_VEL_MANUAL
    # two true points the estimate held the same: apart by the receiver's change of error
    assert (abs(stopped["east"] - push["east"]) < 0.2 + ESTIMATE_SPREAD_H_M
            and abs(stopped["down"] - push["down"]) < 0.5 + ESTIMATE_SPREAD_V_M)
    assert math.hypot(stopped["vn"], stopped["ve"], stopped["vd"]) < 0.3, stopped
    assert math.dist([held[k] for k in ("north", "east", "down")],
                     [stopped[k] for k in ("north", "east", "down")]) < 0.5
    assert truth.rows[-1]["landed"] == 1.0
    # on the wire: MAVSDK's x, z as int16(value * 1000), z in 0..1000
    tlog = mavutil.mavlink_connection(str(next(tmp_path.glob("*.tlog"))))
    sent = set()
    while (msg := tlog.recv_match(type="MANUAL_CONTROL")) is not None:
        sent.add((msg.x, msg.y, msg.z, msg.r, msg.target))
    assert {(0, 0, 500, 0, 1), (0, 0, 1000, 0, 1), (1000, 0, 500, 0, 1), (0, 0, 0, 0, 1)} <= sent


# =========================================================================== QGC virtual joystick

class VirtualJoystick:
    """QGroundControl with the virtual joystick on: 255/190, a GCS heartbeat every second,
    MANUAL_CONTROL every 40 ms (VirtualJoystick.qml's Timer) to the vehicle: x = right
    stick up (pitch forward), y = right stick right, z = left stick 0..1000 (PX4: positive
    range only, auto-centred at 500), r = left stick right, each times 1000
    (Vehicle::sendJoystickDataThreadSafe)."""

    PERIOD_S = 0.04

    def __init__(self, port: int):
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=M.MAV_COMP_ID_MISSIONPLANNER)
        self.sticks: tuple[int, int, int, int] | None = None
        self.texts: list[str] = []
        self._chunks: dict[int, str] = {}
        self.t_s = 0.0
        self._last_hb = self._last_stick = 0.0
        self.recv("HEARTBEAT", 20)

    def pump(self) -> None:
        now = time.monotonic()
        if now - self._last_hb >= 1.0:
            self._last_hb = now
            self.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, M.MAV_MODE_MANUAL_ARMED,
                                         0, M.MAV_STATE_ACTIVE)
        if self.sticks is not None and now - self._last_stick >= self.PERIOD_S:
            self._last_stick = now
            self.conn.mav.manual_control_send(1, *self.sticks, 0)

    def recv(self, kind: str, timeout_s: float = 10.0, condition=lambda m: True):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.pump()
            msg = self.conn.recv_match(blocking=True, timeout=0.01)
            if msg is None or msg.get_srcSystem() != 1 or msg.get_srcComponent() != 1:
                continue
            if hasattr(msg, "time_boot_ms"):
                self.t_s = max(self.t_s, msg.time_boot_ms * 1e-3)
            if msg.get_type() == "STATUSTEXT":
                self._statustext(msg)
            if msg.get_type() == kind and condition(msg):
                return msg
        raise AssertionError(f"no {kind} within {timeout_s} s (texts: {self.texts[-5:]})")

    def _statustext(self, msg) -> None:
        """QGC's reassembly: chunks of one id until one shorter than 50 characters."""
        if msg.id == 0:
            self.texts.append(msg.text)
            return
        text = self._chunks.pop(msg.id, "") + msg.text
        if len(msg.text) < 50:
            self.texts.append(text)
        else:
            self._chunks[msg.id] = text

    def wait_sim(self, seconds: float) -> float:
        """Keep the joystick going for ``seconds`` of simulation time; the time then."""
        end = self.t_s + seconds
        self.recv("LOCAL_POSITION_NED", 60.0, lambda m: m.time_boot_ms * 1e-3 >= end)
        return self.t_s

    def set_mode(self, custom_mode: int) -> None:
        self.conn.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode)

    def mode_is(self, custom_mode: int, timeout_s: float = 5.0):
        return self.recv("HEARTBEAT", timeout_s, lambda m: m.custom_mode == custom_mode)

    def text(self, fragment: str, timeout_s: float = 5.0) -> str:
        """The next (reassembled) STATUSTEXT containing ``fragment``."""
        seen = len(self.texts)

        def found(_msg) -> bool:
            return any(fragment in t for t in self.texts[seen:])
        self.recv("STATUSTEXT", timeout_s, found)
        return next(t for t in self.texts[seen:] if fragment in t)

    def arm(self) -> int:
        self.conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        return self.recv("COMMAND_ACK", 5, lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM).result

    def set_param(self, name: str, value: float) -> None:
        self.conn.mav.param_set_send(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
        self.recv("PARAM_VALUE", 5, lambda m: m.param_id == name)


ALTCTL, POSCTL, STABILIZED, HOLD, RTL = 0x00020000, 0x00030000, 0x00070000, 0x03040000, 0x05040000


def test_qgc_virtual_joystick_altitude_stabilized_and_stick_loss(shared_sitl):
    sitl, ep = start_shared(shared_sitl)
    qgc = VirtualJoystick(ep.gcs_remote[1])
    qgc.set_param("COM_RC_LOSS_T", RC_LOSS_T_S)

    # no joystick yet: the mode switch is refused with PX4's reason, the mode stays Hold
    qgc.set_mode(ALTCTL)
    assert "No manual control input" in qgc.text("Switching to Altitude")
    qgc.mode_is(HOLD)

    # the virtual joystick on, the throttle pushed up: the switch works, arming does not
    qgc.sticks = (0, 0, 1000, 0)
    qgc.wait_sim(0.5)
    qgc.set_mode(ALTCTL)
    qgc.mode_is(ALTCTL)
    assert qgc.arm() == M.MAV_RESULT_DENIED
    qgc.text("Arming denied: throttle above center")
    qgc.sticks = (0, 0, 500, 0)                                 # auto-centred throttle
    qgc.wait_sim(0.2)
    assert qgc.arm() == M.MAV_RESULT_ACCEPTED

    # Altitude: the thrust stick at 80 % climbs at PX4's expo of it times MPC_Z_VEL_MAX_UP
    qgc.sticks = (0, 0, 800, 0)
    climb_from = qgc.wait_sim(8.0)
    climb_to = qgc.wait_sim(4.0)
    qgc.sticks = (0, 0, 500, 0)
    centred_at = qgc.wait_sim(6.0)
    hold_to = qgc.wait_sim(3.0)

    # Stabilized: the right stick 40 % back commands 40 % of MPC_MAN_TILT_MAX nose up
    qgc.set_mode(STABILIZED)
    qgc.mode_is(STABILIZED)
    qgc.sticks = (-400, 0, 500, 0)
    tilt_from = qgc.wait_sim(1.0)
    tilt_to = qgc.wait_sim(1.5)
    qgc.sticks = (0, 0, 500, 0)
    qgc.set_mode(POSCTL)
    qgc.mode_is(POSCTL)
    qgc.wait_sim(3.0)

    # the joystick switched off in flight: RC loss after COM_RC_LOSS_T, COM_FAIL_ACT_T's Hold
    # (5 s, PX4), then NAV_RCL_ACT 2 (Return)
    qgc.sticks = None
    lost_at = qgc.t_s
    qgc.text("Manual control lost", 30)
    qgc.mode_is(HOLD)
    qgc.mode_is(RTL, 30)
    returned_at = qgc.t_s
    assert "Manual control loss: switching to RTL in 5 seconds" in qgc.texts

    truth = Truth(sitl.truth())
    expected_climb = expo_deadzone(0.6) * 3.0                   # MPC_Z_VEL_MAX_UP 3 m/s
    climbing = truth.between(climb_from, climb_to)
    assert all(abs(-r["vd"] - expected_climb) < 0.1 for r in climbing), (expected_climb, climbing[::25])
    assert all(abs(r["vd"]) < 0.1 for r in truth.between(centred_at, hold_to))
    pitch = [math.degrees(r["pitch"]) for r in truth.between(tilt_from, tilt_to)]
    assert all(abs(p - 0.4 * 35.0) < 1.0 + ESTIMATE_TILT_DEG for p in pitch), pitch[::25]
    assert RC_LOSS_T_S + 5.0 - 0.5 < returned_at - lost_at < RC_LOSS_T_S + 5.0 + 2.0


def test_qgc_virtual_joystick_position_mode_moves_north_and_stops(shared_sitl):
    sitl, ep = start_shared(shared_sitl)
    qgc = VirtualJoystick(ep.gcs_remote[1])
    qgc.set_param("COM_RC_LOSS_T", RC_LOSS_T_S)
    qgc.sticks = (0, 0, 500, 0)
    qgc.wait_sim(0.3)
    qgc.set_mode(POSCTL)
    qgc.mode_is(POSCTL)
    assert qgc.arm() == M.MAV_RESULT_ACCEPTED
    qgc.sticks = (0, 0, 1000, 0)                                # take off with the throttle
    qgc.wait_sim(3.0)
    qgc.sticks = (0, 0, 500, 0)
    push = qgc.wait_sim(15.0)
    qgc.sticks = (1000, 0, 500, 0)                              # right stick fully up: forward
    release = qgc.wait_sim(3.0)
    qgc.sticks = (0, 0, 500, 0)
    stopped = qgc.wait_sim(25.0)
    held = qgc.wait_sim(5.0)
    truth = Truth(sitl.truth())
    p0, p1, p2, p3 = (truth.at(t) for t in (push, release, stopped, held))
    assert -p0["down"] > 4.0 and p1["vn"] > 1.5
    # sideways, the truth strays by what the receiver's error does meanwhile (its change)
    assert p2["north"] - p0["north"] > 6.0 and abs(p2["east"] - p0["east"]) < 0.2 + ESTIMATE_SPREAD_H_M
    assert math.hypot(p2["vn"], p2["ve"], p2["vd"]) < 0.3
    assert math.dist([p3[k] for k in ("north", "east", "down")], [p2[k] for k in ("north", "east", "down")]) < 0.5


# =========================================================================== attitude offboard

def test_mavsdk_attitude_offboard_holds_a_commanded_tilt_and_yaw_rate(shared_sitl):
    sitl, ep = start_shared(shared_sitl)
    marks = {}

    async def flow():
        from mavsdk.asyncio.plugins.action import ActionAsync
        from mavsdk.asyncio.plugins.offboard import Attitude, AttitudeRate, OffboardAsync
        from mavsdk.asyncio.plugins.param import ParamAsync
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
        async with native_system(ep.api_url) as system:
            telemetry, action, offboard = TelemetryAsync(system), ActionAsync(system), OffboardAsync(system)
            hover = await ParamAsync(system).get_param_float("MPC_THR_HOVER")
            async for health in telemetry.subscribe_health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    break
            await action.set_takeoff_altitude(8.0)
            await action.arm()
            await action.takeoff()
            deadline = time.monotonic() + 60.0
            while (await telemetry.position()).relative_altitude_m < 7.5 and time.monotonic() < deadline:
                await asyncio.sleep(0.1)
            await asyncio.sleep(1.0)
            yaw = (await telemetry.attitude_euler()).yaw_deg
            roll = 10.0
            await offboard.set_attitude(Attitude(0.0, 0.0, yaw, hover))
            await offboard.start()
            assert await offboard.is_active()
            t = await sim_time_s(telemetry)
            await offboard.set_attitude(Attitude(roll, 0.0, yaw, hover / math.cos(math.radians(roll))))
            marks["tilt"] = t = await until_sim(telemetry, t + 1.0)
            marks["tilt_end"] = t = await until_sim(telemetry, t + 1.5)
            await offboard.set_attitude(Attitude(0.0, 0.0, yaw, hover))
            t = await until_sim(telemetry, t + 2.0)
            await offboard.set_attitude_rate(AttitudeRate(0.0, 0.0, 30.0, hover))
            marks["rate"] = t = await until_sim(telemetry, t + 1.0)
            marks["rate_end"] = t = await until_sim(telemetry, t + 1.5)
            await offboard.set_attitude(Attitude(0.0, 0.0, 0.0, hover))
            await until_sim(telemetry, t + 2.0)
            await offboard.stop()

            async def holding():
                return (await telemetry.flight_mode()).name == "HOLD"
            await eventually(holding, 5.0, "Hold after offboard")

    run(flow(), FLOW_TIMEOUT_S)
    truth = Truth(sitl.truth())
    tilted = truth.between(marks["tilt"], marks["tilt_end"])
    assert tilted and all(abs(math.degrees(r["roll"]) - 10.0) < 1.0 for r in tilted), tilted[::25]
    assert all(abs(math.degrees(r["pitch"])) < 1.0 for r in tilted)
    turning = truth.between(marks["rate"], marks["rate_end"])
    assert all(abs(math.degrees(r["r"]) - 30.0) < 2.0 for r in turning), turning[::25]
