"""What the vehicle answers to ground-station messages.

One method per message type, found by name (``on_COMMAND_LONG``); commands are
dispatched on their id. Every handler validates its input and returns the
messages to send back; nothing a client sends can raise out of here.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import PositionSetpoint
from ..vehicle import Vehicle
from .dialect import mavlink as mav

ARM_FORCE_MAGIC = 21196
POSITION_ONLY_IGNORE = 0b110111111000        # type_mask bits for velocity, acceleration, yaw rate


class GcsHandlers:
    def __init__(self, vehicle: Vehicle, sysid: int, compid: int):
        self.vehicle = vehicle
        self.sysid, self.compid = sysid, compid
        self._commands = {
            mav.MAV_CMD_COMPONENT_ARM_DISARM: self._arm_disarm,
        }

    def handle(self, msg) -> list:
        handler = getattr(self, f"on_{msg.get_type()}", None)
        if handler is None:
            return []
        try:
            return handler(msg)
        except (ValueError, TypeError, OverflowError):      # malformed content: ignore it
            return []

    def _for_us(self, msg) -> bool:
        return (msg.target_system in (0, self.sysid)
                and getattr(msg, "target_component", 0) in (0, self.compid))

    def _ack(self, msg, command: int, result: int) -> list:
        return [mav.MAVLink_command_ack_message(command, result, 0, 0, msg.get_srcSystem(),
                                                msg.get_srcComponent())]

    def on_COMMAND_LONG(self, msg) -> list:
        if not self._for_us(msg):
            return []
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        command = self._commands.get(msg.command)
        if command is None:
            return self._ack(msg, msg.command, mav.MAV_RESULT_UNSUPPORTED)
        result, texts = command(params)
        return self._ack(msg, msg.command, result) + texts

    def _arm_disarm(self, p) -> tuple[int, list]:
        if not math.isfinite(p[0]) or p[0] not in (0.0, 1.0):
            return mav.MAV_RESULT_DENIED, []
        if p[0] == 0.0:
            self.vehicle.disarm()
            return mav.MAV_RESULT_ACCEPTED, []
        refused = self.vehicle.arm(force=p[1] == ARM_FORCE_MAGIC)
        if refused:
            return mav.MAV_RESULT_DENIED, [mav.MAVLink_statustext_message(
                mav.MAV_SEVERITY_CRITICAL, refused.encode()[:50], 0, 0)]
        return mav.MAV_RESULT_ACCEPTED, []

    def on_SET_POSITION_TARGET_LOCAL_NED(self, msg) -> list:
        """Position and yaw in MAV_FRAME_LOCAL_NED (the full offboard set comes with the
        ground-station issue). Non-finite fields are ignored."""
        if not self._for_us(msg) or msg.coordinate_frame != mav.MAV_FRAME_LOCAL_NED:
            return []
        if msg.type_mask & 0b111:           # position ignored: not a position setpoint
            return []
        position = (msg.x, msg.y, msg.z)
        if not all(math.isfinite(v) for v in position):
            return []
        yaw = msg.yaw if math.isfinite(msg.yaw) and not msg.type_mask & (1 << 10) else (
            float(self.vehicle.state.eta_rad[2]) if self.vehicle.state is not None else 0.0)
        self.vehicle.set_setpoint(PositionSetpoint(np.array(position, dtype=float), yaw))
        return []
