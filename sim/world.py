"""The simulated world on the HIL link: the plant with its failures, battery and SIM_* parameters.

:class:`World` is what :func:`sim.hil_link.run_lockstep` steps. Per lockstep step:

1. :meth:`World.datagram` (step ``k`` at ``time_usec``): the ``--fail`` failures due by
   then are injected; then HIL_SENSOR, the state message and HIL_GPS
   (:class:`sim.hil_messages.HilEncoder`, through the sensor failures), BATTERY_STATUS
   in the first step of each 100 ms of simulation time, and the answers (COMMAND_ACK,
   PARAM_VALUE) to the commands applied since the previous datagram.
2. :meth:`World.handle`: the autopilot's COMMAND_LONG and PARAM_SET frames received
   while waiting for step ``k``'s answer (its datagram included), in arrival order.
3. :meth:`World.advance`: the plant integrates step ``k`` with the answer's controls,
   and the battery drains with the thrust produced.

So a command applies from the step the simulator advances next, its sensor effects from
datagram ``k + 1``, which carries its answer; the same datagrams in the same order give
the same run, byte for byte. The contract is in docs/hil-link.md.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from airframes import G_M_S2
from mavkit.frames import MessageLayout
from mavkit.failures import OK, SENSORS
from mavkit.reset import MAV_CMD_SECTORPILOT_RESET, ResetPose, reset_pose
from mavkit.sim_params import BY_NAME, SIM_PARAMS, decode, encode

from .battery import Battery
from .failures import Failures
from .hil_messages import COMPONENT_ID, SYSTEM_ID, HilEncoder

__all__ = ["World", "BATTERY_PERIOD_US"]

BATTERY_PERIOD_US = 100_000
"""BATTERY_STATUS at 10 Hz of simulation time."""

_COMMAND_LONG = mavlink.MAVLink_command_long_message
_PARAM_SET = mavlink.MAVLink_param_set_message
_INDEX = {p.name: i for i, p in enumerate(SIM_PARAMS)}


def _for_us(msg) -> bool:
    return msg.target_system in (0, SYSTEM_ID) and msg.target_component in (0, COMPONENT_ID)


class World:
    """The simulator ``sim``, encoded by ``encoder``, with its failures, battery and parameters.

    Parameters
    ----------
    sim : sim.Simulator
    encoder : sim.hil_messages.HilEncoder
        Its ``failures`` are the sensor failures of this world.
    failures : iterable of mavkit.failures.FailureSpec
        ``--fail``: injected at their simulation times (:class:`sim.failures.Failures`).
    params : iterable of (name, value)
        ``--param``: SIM_* values in force from the start (checked by
        :func:`mavkit.sim_params.check`).
    log : callable or None
        One line per failure injected or PARAM_SET refused.
    sensors : sim.sensors.Sensors or None
        The sensor models HIL_SENSOR and HIL_GPS come from (sampled on the truth each
        step; sensor failures act on them too); None: encoded from ``sim.measure()``.
    truth : bool
        Send the true state as HIL_STATE_QUATERNION in every step's datagram (with the
        ODOMETRY state message).
    """

    def __init__(self, sim, encoder: HilEncoder, failures=(), params=(), log=None, sensors=None,
                 truth: bool = False):
        self.sim, self.encoder, self.log = sim, encoder, log
        self.sensors, self.truth = sensors, truth
        physical = sim.airframe.physical
        self.battery = Battery(physical.m_kg, physical.m_kg * G_M_S2 / 4.0)
        self.failures = Failures(sim, encoder.failures, self.battery, failures, log, models=sensors)
        self.params = {p.name: p.default for p in SIM_PARAMS}
        self._setters = {
            "SIM_BAT_ENABLE": lambda v: setattr(self.battery, "enabled", bool(v)),
            "SIM_BAT_DRAIN": lambda v: setattr(self.battery, "drain_s", v),
            "SIM_BAT_MIN_PCT": lambda v: setattr(self.battery, "min_pct", v),
            "SIM_GPS_USED": self._set_satellites,
        }
        for name, value in params:
            self.set_param(name, value)
        self._layouts = {cls.id: MessageLayout(cls) for cls in (_COMMAND_LONG, _PARAM_SET)}
        self._handlers = {_COMMAND_LONG.id: self._command_long, _PARAM_SET.id: self._param_set}
        self._answers: list[bytes] = []
        self._battery_slot = -1
        self._Ts_s = sim.airframe.control.Ts_s
        self._Tmax_N = physical.Tmax_N
        self.time_usec = 0
        self.battery.power = self.battery.relative_power(sim.rotor_thrust_N)

    def _set_satellites(self, satellites: int) -> None:
        self.encoder.failures.set_satellites(satellites)
        if self.sensors is not None:
            self.sensors.gps.satellites_used = int(satellites)

    def set_param(self, name: str, value) -> None:
        """Put a checked SIM_* value in force."""
        self.params[name] = value
        self._setters[name](value)

    # ---- one lockstep step ---------------------------------------------------------------

    def datagram(self, time_usec: int) -> bytes:
        """The datagram of the step at ``time_usec`` (see the module docstring)."""
        self.time_usec = time_usec
        due = self.failures.next_due_us
        if due is not None and time_usec >= due:
            self.failures.due(time_usec)
        sim = self.sim
        readings = None if self.sensors is None else self.sensors.sample(
            time_usec * 1e-6, sim.true_signals()[0])
        data = self.encoder.datagram(time_usec, sim.measure(), sim.wind_ned_m_s, readings,
                                     sim.truth() if self.truth else None)
        slot = time_usec // BATTERY_PERIOD_US
        if slot != self._battery_slot:
            self._battery_slot = slot
            if self.battery.reporting:
                data += self.encoder.battery_status(self.battery.reading())
        if self._answers:
            data += b"".join(self._answers)
            self._answers.clear()
        return data

    def handle(self, commands) -> None:
        """Apply the autopilot's ``(msgid, payload)`` command frames in order; their answers
        go into the next datagram. Malformed frames are dropped."""
        for msgid, payload in commands:
            try:
                msg = self._layouts[msgid].build(payload)
            except (ValueError, UnicodeError):
                continue
            if _for_us(msg):
                self._handlers[msgid](msg)

    def advance(self, controls) -> None:
        """Integrate one control period holding ``controls`` (T_c,i / Tmax, in [0, 1])."""
        Tmax_N = self._Tmax_N
        self.sim.advance([c * Tmax_N for c in controls], self._Ts_s)
        self.battery.update(self._Ts_s, self.sim.rotor_thrust_N)

    # ---- commands ------------------------------------------------------------------------

    def _command_long(self, msg) -> None:
        if msg.command == MAV_CMD_SECTORPILOT_RESET:
            pose = reset_pose(msg.param1, msg.param2, msg.param3, msg.param4)
            if isinstance(pose, str):
                if self.log is not None:
                    self.log(pose)
                result = mavlink.MAV_RESULT_DENIED
            else:
                self.reset(pose)
                result = mavlink.MAV_RESULT_ACCEPTED
        elif msg.command != mavlink.MAV_CMD_INJECT_FAILURE:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        elif not all(map(math.isfinite, (msg.param1, msg.param2, msg.param3))):
            result = mavlink.MAV_RESULT_DENIED
        else:
            injected = self.failures.inject(round(msg.param1), round(msg.param2),
                                            round(msg.param3), self.time_usec)
            result = mavlink.MAV_RESULT_ACCEPTED if injected else mavlink.MAV_RESULT_UNSUPPORTED
        self._answers.append(self.encoder.command_ack(msg.command, result))

    def reset(self, pose: ResetPose) -> None:
        """MAV_CMD_SECTORPILOT_RESET: the vehicle at rest on the ground at ``pose``
        (:meth:`sim.Simulator.place`: rotors stopped and whole, wind and gust afresh), every
        injected failure cleared and the ``--fail`` failures still to come dropped, the
        sensors as at start, their random streams too (:meth:`sim.sensors.Sensors.restart`:
        a reset vehicle reads what a fresh one reads), the battery full. Time goes on; the SIM_* parameters stay as they are."""
        self.sim.place((pose.north_m, pose.east_m, pose.down_m), pose.yaw_rad)
        failures = self.failures
        failures.motor_gain = [1.0] * len(failures.motor_gain)
        failures.battery.failure = OK
        for unit in SENSORS:
            failures.sensors.set(unit, OK)
        failures.clear_schedule()
        if self.sensors is not None:
            self.sensors.restart()          # every sensor as at start, its noise too
        self.battery.soc = 1.0
        self.battery.power = self.battery.relative_power(self.sim.rotor_thrust_N)
        self._battery_slot = -1                      # the full battery in the next datagram
        if self.log is not None:
            self.log(f"reset at north {pose.north_m:g} m, east {pose.east_m:g} m, "
                     f"yaw {pose.yaw_rad:.3f} rad, t = {self.time_usec * 1e-6:.3f} s")

    def _param_set(self, msg) -> None:
        name = msg.param_id
        param = BY_NAME.get(name)
        if param is None:
            return                                   # not ours: no answer (as PX4)
        try:
            self.set_param(name, decode(param, msg.param_value, msg.param_type))
        except ValueError as refused:
            if self.log is not None:
                self.log(f"PARAM_SET refused: {refused}")
        self._answers.append(self.encoder.param_value(
            name, encode(param, self.params[name]), param.param_type, len(SIM_PARAMS), _INDEX[name]))
