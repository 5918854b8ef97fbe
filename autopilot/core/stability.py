"""The sector-stability monitor: eq. 18 and Corollary 1 for each loop of Table II.

For a loop whose plant maps the controller output x to the measured output y,
the paper's sector coefficient is the cumulative ratio

    a(T) = <y, x>_T / ||x_T||^2,        (eq. 18)

reported once the input energy ||x_T||^2 exceeds eps_min, with y measured
from its value when the monitor starts (Definition 3 assumes y(0) = 0).
Corollary 1: the loop with gain k is l2-stable if a >= 0, or if a < 0 and
0 < k < -1/a; we report the margin -k a (below 1 means satisfied).

Apart from the paper's estimate, :class:`SectorEstimate` keeps a windowed one
with exponential forgetting (time constant ``window_s``) for watching recent
behaviour in flight. It is only ever reported as ``a_windowed``; the verdict is
always the paper's cumulative one.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

from .messages import LoopSignals, Vector


class Loop(IntEnum):
    """The four loops of Table II (values match the MAVLink enum SECTOR_LOOP)."""

    ANGULAR_MOMENTUM = 0    # k_yw:   Gamma_c -> y_w
    ATTITUDE = 1            # k_eta:  k_eta e_eta -> eta
    VELOCITY = 2            # k_vI:   k_vI e_v -> v_I
    POSITION = 3            # k_zeta: k_zeta e_zeta -> zeta - zeta(0)


ALL_LOOPS = frozenset(Loop)
"""Every loop closed: a position setpoint, flown by all four loops."""


class Status(IntEnum):
    """Corollary 1's verdict (values match the MAVLink enum SECTOR_STATUS)."""

    INSUFFICIENT_EXCITATION = 0
    SATISFIED = 1
    VIOLATED = 2
    IDLE = 3                    # the loop is not running (disarmed, or not closed in this mode)

    @property
    def key(self) -> str:
        """The name in JSON, logs and reports: ``insufficient_excitation``, ``satisfied``, ..."""
        return self.name.lower()

    @property
    def label(self) -> str:
        """The name for people: ``insufficient excitation``, ``satisfied``, ..."""
        return self.key.replace("_", " ")

    @classmethod
    def key_of(cls, value: int) -> str:
        """The key of a status number from the wire (the number itself if unknown)."""
        try:
            return cls(int(value)).key
        except ValueError:
            return str(value)


GAIN_NAME = {Loop.ANGULAR_MOMENTUM: "k_yw", Loop.ATTITUDE: "k_eta",
             Loop.VELOCITY: "k_vI", Loop.POSITION: "k_zeta"}


class SectorReport(NamedTuple):
    """One loop's sector coefficient and Corollary 1's verdict (immutable, like the
    messages of :mod:`autopilot.core.messages`)."""

    loop: Loop
    k: float
    a: float | None             # eq. 18, None until ||x_T||^2 > eps_min
    bound: float | None         # -1/a when a < 0 (Corollary 1: k must stay below it)
    margin: float | None        # -k a; below 1 means satisfied
    input_energy: float         # ||x_T||^2
    a_windowed: float | None    # exponentially forgetting estimate, for run-time watching
    status: Status


def corollary1(k: float, a: float | None) -> Status:
    """Corollary 1: satisfied when a >= 0 (any k > 0), or a < 0 and 0 < k < -1/a."""
    if a is None:
        return Status.INSUFFICIENT_EXCITATION
    if k <= 0.0:
        return Status.VIOLATED
    if a >= 0.0:
        return Status.SATISFIED
    return Status.SATISFIED if k < -1.0 / a else Status.VIOLATED


class SectorEstimate:
    """Running <y, x>_T and ||x_T||^2 for one loop, plus a windowed pair."""

    def __init__(self, loop: Loop, eps_min: float, Ts_s: float, window_s: float):
        if eps_min <= 0.0 or Ts_s <= 0.0 or window_s <= 0.0:
            raise ValueError("eps_min, Ts and the window time constant must be positive")
        self.loop = loop
        self.Ts_s = Ts_s
        self.configure(eps_min, window_s)
        self.reset()

    def configure(self, eps_min: float, window_s: float) -> None:
        """New eps_min and window time constant; the sums are kept."""
        if eps_min <= 0.0 or window_s <= 0.0:
            raise ValueError("eps_min and the window time constant must be positive")
        self.eps_min, self.window_s = eps_min, window_s
        self.forget = math.exp(-self.Ts_s / window_s)

    def reset(self) -> None:
        """Start again: the next sample's y becomes y(0)."""
        self._y0: tuple[float, ...] | None = None
        self.yx = self.xx = 0.0
        self.yx_w = self.xx_w = 0.0
        self.samples = 0

    def update(self, x: Vector, y: Vector) -> None:
        """Add one sample of the loop's 3-vectors x and y to the sums.

        Plain Python floats, unrolled: on three elements numpy's fixed cost per
        call is most of the work. The sums run in index order, as ``@`` does for
        such short vectors.
        """
        if self._y0 is None:
            self._y0 = tuple(y)
        (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = x, y, self._y0
        yx = (y0 - z0) * x0 + (y1 - z1) * x1 + (y2 - z2) * x2
        xx = x0 * x0 + x1 * x1 + x2 * x2
        self.yx += yx
        self.xx += xx
        self.yx_w = self.forget * self.yx_w + yx
        self.xx_w = self.forget * self.xx_w + xx
        self.samples += 1

    @property
    def a(self) -> float | None:
        return self.yx / self.xx if self.xx > self.eps_min else None

    @property
    def a_windowed(self) -> float | None:
        return self.yx_w / self.xx_w if self.xx_w > self.eps_min else None

    def report(self, k: float, running: bool = True) -> SectorReport:
        """Corollary 1 for gain ``k``; a loop that is not ``running`` reports IDLE."""
        a = self.a
        bound = -1.0 / a if a is not None and a < 0.0 else None
        margin = -k * a if a is not None else None
        return SectorReport(loop=self.loop, k=k, a=a, bound=bound, margin=margin,
                            input_energy=self.xx, a_windowed=self.a_windowed,
                            status=corollary1(k, a) if running else Status.IDLE)


class StabilityMonitor:
    """The four loops' estimates, fed with each step's :class:`LoopSignals`."""

    def __init__(self, Ts_s: float, eps_min: dict[Loop, float], window_s: float):
        self.loops = {loop: SectorEstimate(loop, eps_min[loop], Ts_s, window_s) for loop in Loop}

    def reset(self) -> None:
        for estimate in self.loops.values():
            estimate.reset()

    def configure(self, eps_min: dict[Loop, float], window_s: float) -> None:
        """New eps_min per loop and window time constant, from the next sample on."""
        for loop, estimate in self.loops.items():
            estimate.configure(eps_min[loop], window_s)

    def update(self, s: LoopSignals, closed: frozenset = ALL_LOOPS) -> None:
        """One step's samples of the ``closed`` loops (``ControlOutput.closed_loops``); a
        loop that was not closed takes no sample, its sums wait for it."""
        L = self.loops
        if closed is ALL_LOOPS:
            L[Loop.ANGULAR_MOMENTUM].update(s.x_yw, s.y_yw)
            L[Loop.ATTITUDE].update(s.x_eta, s.y_eta)
            L[Loop.VELOCITY].update(s.x_vI, s.y_vI)
            L[Loop.POSITION].update(s.x_zeta, s.y_zeta)
            return
        for loop, x, y in ((Loop.ANGULAR_MOMENTUM, s.x_yw, s.y_yw), (Loop.ATTITUDE, s.x_eta, s.y_eta),
                           (Loop.VELOCITY, s.x_vI, s.y_vI), (Loop.POSITION, s.x_zeta, s.y_zeta)):
            if loop in closed:
                L[loop].update(x, y)

    def reports(self, gains: dict[Loop, float], running=frozenset(Loop)) -> tuple[SectorReport, ...]:
        """Each loop's report; the loops not in ``running`` report IDLE."""
        return tuple(self.loops[loop].report(gains[loop], loop in running) for loop in Loop)
