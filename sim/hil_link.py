"""The simulator's end of the HIL link: a UDP socket in lockstep with one autopilot.

:class:`HilLink` owns the socket and the autopilot's address (the source of the
latest valid MAVLink datagram, so a restarted autopilot is picked up), and
:meth:`HilLink.exchange` sends one step's datagram until the matching
HIL_ACTUATOR_CONTROLS arrives, keeping the autopilot's commands to the world that
arrive meanwhile (:attr:`HilLink.commands`). :func:`run_lockstep` is the step loop
of a :class:`sim.world.World`. The protocol is specified in ``docs/hil-link.md``.
"""

from __future__ import annotations

import socket
import struct
import sys
from time import monotonic, perf_counter

from .hil_messages import clamp_controls, decode_datagram

__all__ = ["HilLink", "run_lockstep", "RESEND_TIMEOUT_S", "MAX_DATAGRAM_BYTES"]

RESEND_TIMEOUT_S = 0.1
"""Wall time without the matching answer after which a step's datagram is sent again
(also the receive timeout: at most ~10 re-sends per second to a silent autopilot)."""

MAX_DATAGRAM_BYTES = 4096


def _log(text: str) -> None:
    try:
        print(f"sim: {text}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass    # stderr closed (the launcher went away): keep simulating


def _address(addr) -> str:
    return f"{addr[0]}:{addr[1]}"


class HilLink:
    """A bound UDP socket and the autopilot's address.

    Parameters
    ----------
    host, port : str, int
        Where to bind (``port`` 0: an ephemeral port, see :attr:`address`).
    log : callable
        Receives one line per event (autopilot connected / moved, clamped controls).
    busy_poll_s : float
        Before each blocking receive, poll the socket for up to this long (0: block at
        once). With the autopilot on another core this saves the ~80-100 us wake-up of
        a blocked process at every step (docs/sitl.md, Speed); a silent autopilot still
        finds the simulator blocked after the window, not spinning.

    :attr:`commands` collects the ``(msgid, payload)`` of the COMMAND_LONG and PARAM_SET
    frames of every valid datagram received, in arrival order, until the caller takes them.
    """

    def __init__(self, host: str, port: int, log=_log, busy_poll_s: float = 0.0):
        self.log = log
        self.busy_poll_s = busy_poll_s
        self.autopilot = None
        self.commands: list[tuple[int, bytes]] = []
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((host, port))
            timeout_us = round(RESEND_TIMEOUT_S * 1e6)
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO,
                                 struct.pack("ll", timeout_us // 1_000_000, timeout_us % 1_000_000))
        except BaseException:
            self.sock.close()
            raise
        self.address = self.sock.getsockname()[:2]

    def close(self) -> None:
        self.sock.close()

    def wait_for_autopilot(self) -> None:
        """Block until the first valid MAVLink datagram names the autopilot."""
        while self.autopilot is None:
            self._receive()

    def exchange(self, datagram: bytes, time_usec: int, on_resend=None):
        """Send ``datagram`` (step ``time_usec``) and return the controls of the first
        HIL_ACTUATOR_CONTROLS answering ``time_usec``; answers to other times are
        ignored. The datagram goes again, unchanged, every :data:`RESEND_TIMEOUT_S`
        without the answer (calling ``on_resend()`` first, if given), and at once to an
        autopilot that appears at a new address."""
        self._send(datagram)
        deadline = monotonic() + RESEND_TIMEOUT_S
        while True:
            previous = self.autopilot
            for answer_usec, controls in self._receive():
                if answer_usec == time_usec:
                    return controls
            if self.autopilot != previous:
                self._send(datagram)
                deadline = monotonic() + RESEND_TIMEOUT_S
            elif monotonic() >= deadline:
                if on_resend is not None:
                    on_resend()
                self._send(datagram)
                deadline = monotonic() + RESEND_TIMEOUT_S

    def _send(self, datagram: bytes) -> None:
        try:
            self.sock.sendto(datagram, self.autopilot)
        except OSError:
            pass    # e.g. no buffer space: the re-send timeout covers it

    def _recvfrom(self):
        """One datagram: polled for up to :attr:`busy_poll_s`, then waited for (raises
        OSError, ``TimeoutError`` included, as ``recvfrom`` does)."""
        if self.busy_poll_s > 0:
            end = perf_counter() + self.busy_poll_s
            while True:
                try:
                    return self.sock.recvfrom(MAX_DATAGRAM_BYTES, socket.MSG_DONTWAIT)
                except BlockingIOError:
                    if perf_counter() >= end:
                        break
        return self.sock.recvfrom(MAX_DATAGRAM_BYTES)

    def _receive(self):
        """The HIL_ACTUATOR_CONTROLS answers of one received datagram, [] on a timeout,
        a socket error (an ICMP port-unreachable of a gone autopilot) or an invalid
        datagram; a valid datagram also updates :attr:`autopilot`."""
        try:
            data, source = self._recvfrom()
        except OSError:
            return []
        valid, answers = decode_datagram(data, self.commands)
        if valid and source != self.autopilot:
            if self.autopilot is None:
                self.log(f"autopilot connected from udp {_address(source)}")
            else:
                self.log(f"autopilot moved from udp {_address(self.autopilot)} to "
                         f"{_address(source)} (restart)")
            self.autopilot = source
        return answers


def run_lockstep(world, link: HilLink, pacer=None, recorder=None) -> None:
    """Serve lockstep steps of ``world`` (:class:`sim.world.World`) until interrupted (the
    caller stops it with an exception).

    Step ``k`` (``time_usec = k Ts``, ``Ts`` the airframe's control sample time):
    exchange ``world.datagram(time_usec)`` for the answering controls, clamp them to
    [0, 1] (logged once), hand the commands received meanwhile to ``world.handle``,
    ``world.advance(controls)`` for ``Ts``, then ``recorder.record(time_usec of the new
    state, sim)`` and ``pacer.pace(sim time)``. While the autopilot is silent,
    ``recorder.flush()`` runs at every re-send.
    """
    sim = world.sim
    Ts_us = round(sim.airframe.control.Ts_s * 1e6)
    on_resend = None if recorder is None else recorder.flush
    link.wait_for_autopilot()
    if pacer is not None:
        pacer.start(0.0)
    clamp_logged = False
    time_usec = 0
    while True:
        controls, clamped = clamp_controls(link.exchange(world.datagram(time_usec), time_usec,
                                                         on_resend))
        if clamped and not clamp_logged:
            link.log(f"clamped controls outside [0, 1] (NaN -> 0) at time_usec {time_usec}; "
                     "logged once")
            clamp_logged = True
        if link.commands:
            commands, link.commands = link.commands, []
            world.handle(commands)
        world.advance(controls)
        time_usec += Ts_us
        if recorder is not None:
            recorder.record(time_usec, sim)
        if pacer is not None:
            pacer.pace(time_usec * 1e-6)
