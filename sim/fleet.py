"""Several vehicles' simulators in one process (``python -m sim --count N``).

Each vehicle keeps what :func:`sim.hil_link.run_lockstep` gives one: its own
:class:`~sim.world.World`, its own bound UDP socket and autopilot (a
:class:`~sim.hil_link.HilLink`: the same adoption, re-send and restart rules), its own
schedule at ``--speed`` (a :class:`~sim.pacing.Pacer`) and its own record. Instead of
blocking on one socket, one ``select`` waits on all of them and on the earliest of the
vehicles' deadlines (a step due, a re-send due), so a step of one vehicle goes out when
it is due and is integrated as soon as its answer arrives, whatever the others do.
The steps each vehicle computes are exactly those of a vehicle alone (lockstep: the
wall clock decides only when, never what).

The vehicles' schedules share one phase (each starts on the first one's baseline when
its autopilot connects within :data:`SHARED_PHASE_S` of it): their steps fall due
together, go out in one burst, and both processes wake once per control period for all
of them instead of once per vehicle.
"""

from __future__ import annotations

import selectors
from time import monotonic

from .hil_link import RESEND_TIMEOUT_S, HilLink
from .hil_messages import clamp_controls
from .pacing import MAX_LAG_S, Pacer

__all__ = ["LockstepVehicle", "run_fleet", "SHARED_PHASE_S"]

SHARED_PHASE_S = MAX_LAG_S / 2
"""A vehicle whose autopilot connects later than this after the fleet's first starts on
its own baseline (catching up a longer gap would be a burst)."""


class _Phase:
    """The fleet's common schedule baseline: the wall time of the first start."""

    def __init__(self):
        self.wall_s: float | None = None

    def baseline(self, now_s: float) -> float:
        if self.wall_s is None or now_s - self.wall_s > SHARED_PHASE_S:
            self.wall_s = now_s if self.wall_s is None else self.wall_s
            return now_s
        return self.wall_s


class LockstepVehicle:
    """One vehicle's lockstep as a state machine driven by :func:`run_fleet`.

    Waiting for its autopilot (no step out yet), then for each step: due (at the
    pacer's time), sent (awaiting the answer until a re-send deadline), answered
    (integrated, the next one due).
    """

    def __init__(self, world, link: HilLink, pacer: Pacer | None = None, recorder=None, log=None,
                 phase: _Phase | None = None):
        self.world, self.link, self.pacer, self.recorder = world, link, pacer, recorder
        self.phase = phase or _Phase()
        self.log = log or link.log
        self.Ts_us = round(world.sim.airframe.control.Ts_s * 1e6)
        self.time_usec = 0
        self.datagram: bytes | None = None      # the step out, awaiting its answer
        self.deadline_s = 0.0                   # re-send (while awaiting) or send (while due)
        self.due_s: float | None = None         # the next step's send time, once started
        self._clamp_logged = False

    @property
    def late(self) -> int:
        return self.pacer.late if self.pacer is not None else 0

    def next_event_s(self) -> float | None:
        """When :meth:`on_time` has something to do (None: only a datagram can wake us)."""
        if self.datagram is not None:
            return self.deadline_s
        return self.due_s

    def on_readable(self, now_s: float) -> None:
        link = self.link
        started = link.autopilot is not None
        previous = link.autopilot
        answers = link._receive()
        if not started:
            if link.autopilot is not None:          # the first valid datagram: start
                now = monotonic()
                if self.pacer is not None:
                    self.pacer.start(0.0, self.phase.baseline(now))
                self._send_step(now)
            return
        if self.datagram is None:
            return                                  # an answer to an old step
        for answer_usec, controls in answers:
            if answer_usec == self.time_usec:
                link.steps += 1
                self._finish_step(controls)
                return
        if link.autopilot != previous:              # a restarted autopilot: at once
            self._resend(now_s, count=False)

    def on_time(self, now_s: float) -> None:
        link = self.link
        if self.datagram is None:
            if self.due_s is not None and now_s >= self.due_s:
                self._send_step(now_s)
            return
        if link._candidate is not None and now_s - link._heard_s >= RESEND_TIMEOUT_S:
            link._adopt(link._candidate, now_s)
            self._resend(now_s, count=False)
        elif now_s >= self.deadline_s:
            if self.recorder is not None:
                self.recorder.flush()
            self._resend(now_s, count=True)

    def _send_step(self, now_s: float) -> None:
        self.datagram = self.world.datagram(self.time_usec)
        self.due_s = None
        self.link._send(self.datagram)
        self.deadline_s = now_s + RESEND_TIMEOUT_S

    def _resend(self, now_s: float, count: bool) -> None:
        if count:
            self.link.resends += 1
        self.link._send(self.datagram)
        self.deadline_s = now_s + RESEND_TIMEOUT_S

    def _finish_step(self, raw_controls) -> None:
        controls, clamped = clamp_controls(raw_controls)
        if clamped and not self._clamp_logged:
            self.log(f"clamped controls outside [0, 1] (NaN -> 0) at time_usec {self.time_usec}; "
                     "logged once")
            self._clamp_logged = True
        link = self.link
        if link.commands:
            commands, link.commands = link.commands, []
            self.world.handle(commands)
        self.world.advance(controls)
        self.datagram = None
        self.time_usec += self.Ts_us
        if self.recorder is not None:
            self.recorder.record(self.time_usec, self.world.sim)
        self.due_s = monotonic() if self.pacer is None else self.pacer.due(self.time_usec * 1e-6)


def run_fleet(vehicles: list[LockstepVehicle]) -> None:
    """Serve every vehicle's lockstep until interrupted (the caller stops it with an
    exception, as :func:`sim.hil_link.run_lockstep`)."""
    phase = _Phase()
    with selectors.DefaultSelector() as selector:
        for vehicle in vehicles:
            vehicle.phase = phase
            selector.register(vehicle.link.sock, selectors.EVENT_READ, vehicle)
        while True:
            now = monotonic()
            for vehicle in vehicles:
                vehicle.on_time(now)
            wake = [t for t in (v.next_event_s() for v in vehicles) if t is not None]
            timeout = max(0.0, min(wake) - monotonic()) if wake else RESEND_TIMEOUT_S
            for key, _ in selector.select(timeout):
                key.data.on_readable(monotonic())
