"""The simulator facade: initial conditions, held motor commands, measurements.

Typical lockstep use, once per control period ``Ts``::

    sim = Simulator(load_airframe("starmac"), effects=parse_effects("all"), seed=1)
    m = sim.measure()
    sim.advance(thrust_cmd_N, Ts)       # commands held for Ts, physics at 1 kHz

Each ``advance`` is one compiled call, :func:`sim.period.run_period` (physics,
then sampling). This class owns time (a whole number of physics steps), the
random streams, the delay line and the argument checks.
"""

from __future__ import annotations

import math

import numpy as np

from airframes import G_M_S2, Airframe, load_airframe

from ._jit import from_numpy, to_list, vector
from .attitude import quaternion_from_euler
from .digital import DelayLine, DigitalEffects, digital_params, jitter_steps
from .effects import parse_effects
from .measurement import N_SIGNALS, N_Y, Imu, Measurement
from .params import C_HELD, C_NEW, N_C, P_WIND_N, make_params
from .period import run_period, sample_into
from .state import N_ROTORS, PD, QUATERNION, T1, State
from .streams import NormalStream
from .wind import Wind, initial_gust

__all__ = ["Simulator"]

_F64 = np.dtype(float)


def _floats(values) -> list:
    """Rotor commands as a list of floats; ``tolist`` is ~10x cheaper than
    ``list(map(float, a))`` on the float array a controller hands over."""
    if type(values) is np.ndarray and values.dtype is _F64 and values.ndim == 1:
        return values.tolist()
    return list(map(float, values))


class Simulator:
    """A quadrotor in lockstep: ``advance`` with held commands, then ``measure``.

    Parameters
    ----------
    airframe : Airframe or str
        An airframe, or a name / path for :func:`airframes.load_airframe`.
    effects : frozenset of str or str
        Effects to switch on (:data:`sim.EFFECTS`; a string goes through
        :func:`sim.parse_effects`).
    seed : int
        Seeds the wind, noise and jitter streams (independent of each other).
    physics_rate_hz : float
        RK4 rate.
    initial_position_ned_m, initial_yaw_rad :
        Where the vehicle starts, level and at rest.
    start_hovering : bool
        True: airborne with every rotor at ``m g / 4`` (an equilibrium). False:
        rotors stopped; landed if ``down == 0``, falling if above the ground.
    digital : DigitalEffects
        Magnitudes of the digital effects.
    wind : Wind
        Wind statistics for the ``wind`` effect.
    """

    def __init__(self, airframe: Airframe | str, effects: frozenset | str = frozenset(),
                 seed: int = 0, physics_rate_hz: float = 1000.0,
                 initial_position_ned_m=(0.0, 0.0, 0.0), initial_yaw_rad: float = 0.0,
                 start_hovering: bool = False, digital: DigitalEffects = DigitalEffects(),
                 wind: Wind = Wind()):
        self.airframe = airframe if isinstance(airframe, Airframe) else load_airframe(airframe)
        self.effects = parse_effects(effects)
        if not (math.isfinite(physics_rate_hz) and physics_rate_hz > 0.0):
            raise ValueError(f"physics_rate_hz must be positive, got {physics_rate_hz!r}")
        self.physics_rate_hz = float(physics_rate_hz)
        self.physics_dt_s = 1.0 / self.physics_rate_hz
        self.digital, self.wind = digital, wind
        self._p = make_params(self.airframe, self.effects, wind, self.physics_dt_s)
        self._d = digital_params(digital, self.effects)
        self._wind_on, self._noise_on = "wind" in self.effects, "noise" in self.effects
        self._jitter_on = "jitter" in self.effects
        self._corrupted = bool(self.effects & {"noise", "quantization"})
        self._no_noise = vector([0.0] * N_SIGNALS)
        self._calm = {}                       # n_steps -> zero gust noise, when wind is off
        self._y = vector([0.0] * (2 * N_Y))   # exact, then measured signal vector
        self._seed, self._position, self._yaw, self._hovering = seed, None, None, None
        self._motor_gain = None               # None: every rotor whole (see motor_gain)
        self.reset(seed, initial_position_ned_m, initial_yaw_rad, start_hovering)

    # ---- initial conditions -------------------------------------------------------------

    def reset(self, seed: int | None = None, initial_position_ned_m=None,
              initial_yaw_rad: float | None = None, start_hovering: bool | None = None) -> None:
        """Back to time 0 and the initial conditions; ``None`` keeps the previous value."""
        self._seed = self._seed if seed is None else seed
        if initial_position_ned_m is not None:
            self._position = tuple(float(c) for c in initial_position_ned_m)
        self._yaw = self._yaw if initial_yaw_rad is None else float(initial_yaw_rad)
        self._hovering = self._hovering if start_hovering is None else bool(start_hovering)
        wind_ss, noise_ss, jitter_ss = np.random.SeedSequence(self._seed).spawn(3)
        wind_rng = np.random.default_rng(wind_ss)
        gust = initial_gust(self.wind, wind_rng) if self._wind_on else [0.0] * 3
        self._gust = vector(gust)
        self._wind_noise = NormalStream(wind_rng)
        self._noise = NormalStream(np.random.default_rng(noise_ss))
        self._jitter_rng = np.random.default_rng(jitter_ss)
        self._steps = 0
        self.state = self._initial_state()

    def place(self, position_ned_m, yaw_rad: float) -> None:
        """A reset without a restart (docs/hil-link.md, *Reset*): the vehicle at rest at
        ``position_ned_m`` (on the ground when down is 0) and ``yaw_rad``, level, rotors
        stopped; every rotor whole again, the mean wind back to :attr:`wind`'s and a new gust
        drawn from its stationary distribution (from the wind stream, so a run repeats).
        Time, the random streams and the initial conditions of :meth:`reset` go on."""
        n, e, d = (float(c) for c in position_ned_m)
        yaw = float(yaw_rad)
        if not all(math.isfinite(c) for c in (n, e, d, yaw)) or d > 0.0:
            raise ValueError(f"place: position must be finite and not below the ground (down <= 0), "
                             f"yaw finite, got {position_ned_m}, {yaw_rad}")
        self._motor_gain = None
        for i, v in enumerate(self.wind.mean_ned_m_s):
            self._p[P_WIND_N + i] = v
        if self._wind_on:
            draw = self._wind_noise.take(3).tolist()
            self._gust[:] = [s * z for s, z in zip(self.wind.gust_std_ned_m_s, draw)]
        self.state = State(position_ned_m=(n, e, d), quaternion_wxyz=quaternion_from_euler(0.0, 0.0, yaw),
                           thrust_N=(0.0,) * N_ROTORS, landed=(d == 0.0))

    def _initial_state(self) -> State:
        n, e, d = self._position
        if not all(math.isfinite(c) for c in (n, e, d, self._yaw)):
            raise ValueError(f"initial position and yaw must be finite, got {self._position}, "
                             f"{self._yaw}")
        if d > 0.0:
            raise ValueError(f"initial down = {d} m is below the ground (down = 0)")
        T = self.airframe.physical.m_kg * G_M_S2 / N_ROTORS if self._hovering else 0.0
        return State(position_ned_m=(n, e, d),
                     quaternion_wxyz=quaternion_from_euler(0.0, 0.0, self._yaw),
                     thrust_N=(T,) * N_ROTORS, landed=(d == 0.0 and not self._hovering))

    @property
    def state(self) -> State:
        """The exact state (a copy)."""
        return State.unpack(self._x, self._landed)

    @state.setter
    def state(self, state: State) -> None:
        """Replace the state; the held commands become its thrusts and the delay
        line is refilled with it (as after :meth:`reset`)."""
        x = state.pack()
        if not np.all(np.isfinite(x)):
            raise ValueError(f"state must be finite, got {state}")
        if x[PD] > 0.0 or (state.landed and x[PD] != 0.0):
            raise ValueError(f"down = {x[PD]} m: the vehicle must be above the ground, and "
                             "exactly on it (down = 0) when landed")
        x[QUATERNION] /= np.linalg.norm(x[QUATERNION])
        self._x, self._landed = vector(x), state.landed
        self._cmd = vector(state.thrust_N * (N_C // N_ROTORS))
        sample_into(self.time_s, self._x, self._cmd, self._gust, self._p, self._landed,
                    self._normal(), self._d, self._y)
        n_delay = self.digital.delay_samples if "delay" in self.effects else 0
        self._delay = DelayLine(n_delay, self._record())

    # ---- stepping ----------------------------------------------------------------------

    def advance(self, thrust_cmd_N, duration_s: float) -> None:
        """Hold the rotor thrust commands (N, rotors 1..4) for ``duration_s``.

        ``duration_s`` must be a whole number of physics steps. Commands are
        saturated to ``[0, Tmax]`` by the rotor model (eq. 17); a failed rotor's
        saturated command is scaled by its :attr:`motor_gain`.
        """
        cmd = _floats(thrust_cmd_N)
        if len(cmd) != N_ROTORS or not all(map(math.isfinite, cmd)):
            raise ValueError(f"thrust_cmd_N must be {N_ROTORS} finite values, got {thrust_cmd_N!r}")
        if self._motor_gain is not None:
            Tmax = self.airframe.physical.Tmax_N
            cmd = [g * min(max(c, 0.0), Tmax) for c, g in zip(cmd, self._motor_gain)]
        n = self._steps_in(duration_s)
        self._cmd[C_NEW:C_NEW + N_ROTORS] = cmd
        n_late = 0
        if self._jitter_on:
            n_late = jitter_steps(n, self.digital.jitter_max_fraction, self._jitter_rng)
        self._landed = bool(run_period(self._x, self._landed, self._cmd, n_late, n, self.time_s,
                                       self._p, self._d, self._gust, self._gust_noise(n),
                                       self._normal(), self._y))
        self._steps += n
        self._delay.push(self._record())

    def _steps_in(self, duration_s: float) -> int:
        n = round(duration_s * self.physics_rate_hz)
        if n < 1 or abs(n - duration_s * self.physics_rate_hz) > 1e-6:
            raise ValueError(f"duration_s = {duration_s!r} is not a positive whole number of "
                             f"physics steps of {self.physics_dt_s:g} s")
        return n

    def _gust_noise(self, n: int):
        """Standard normals driving the gusts over ``n`` steps (zeros without wind)."""
        if self._wind_on:
            return from_numpy(self._wind_noise.take(3 * n))
        calm = self._calm.get(n)
        if calm is None:
            calm = self._calm[n] = vector([0.0] * (3 * n))
        return calm

    def _normal(self):
        """Standard normals for the measurement noise of one sample (zeros without noise)."""
        return from_numpy(self._noise.take(N_SIGNALS)) if self._noise_on else self._no_noise

    # ---- outputs -----------------------------------------------------------------------

    def _record(self):
        """Keep the exact sample of the signal vector ``_y``; return the measured one."""
        y = to_list(self._y)
        self._truth = (y[:N_Y], self._landed)
        return (y[N_Y:], self._landed) if self._corrupted else self._truth

    def measure(self) -> Measurement:
        """The measurement delivered now, with the digital effects applied."""
        return Measurement.from_signals(self.time_s, *self._delay.output)

    def truth(self) -> Measurement:
        """The exact measurement of the current state, no effects."""
        return Measurement.from_signals(self.time_s, *self._truth)

    def measured_signals(self) -> tuple[list[float], bool]:
        """:meth:`measure` as raw numbers, ``(y, landed)``, for a caller that wants
        only numbers (a lockstep loop): ``y`` is the delivered signal vector, a list
        of ``N_Y`` floats laid out as :mod:`sim.measurement` says (``Y_POSITION``,
        ...). Building the :class:`Measurement` costs about as much as the
        compiled physics step. The list is shared with the simulator: do not modify."""
        return self._delay.output

    def true_signals(self) -> tuple[list[float], bool]:
        """:meth:`truth` as raw numbers, ``(y, landed)``, as :meth:`measured_signals`."""
        return self._truth

    def imu(self) -> Imu:
        """Accelerometer (specific force) and gyro as delivered now, body FRD."""
        m = self.measure()
        return Imu(m.time_s, m.specific_force_frd_m_s2, m.body_rate_frd_rad_s)

    @property
    def time_s(self) -> float:
        """Simulation time: the number of physics steps taken times the step."""
        return self._steps * self.physics_dt_s

    @property
    def landed(self) -> bool:
        """Ground contact now (also in every :class:`Measurement`)."""
        return self._landed

    @property
    def wind_ned_m_s(self) -> tuple[float, float, float]:
        """The wind (mean plus gust) acting over the next physics step; zero without ``wind``."""
        if not self._wind_on:
            return (0.0, 0.0, 0.0)
        return tuple(float(self._p[P_WIND_N + i] + self._gust[i]) for i in range(3))

    def set_mean_wind(self, mean_ned_m_s) -> None:
        """Change the mean wind from the next physics step on (a gust, a front); it acts
        only with the ``wind`` effect on, through ``flapping`` and ``drag``."""
        if not self._wind_on:
            raise ValueError("set_mean_wind needs the wind effect")
        values = [float(v) for v in mean_ned_m_s]
        if len(values) != 3 or not all(map(math.isfinite, values)):
            raise ValueError(f"mean wind must be 3 finite values, got {mean_ned_m_s!r}")
        for i, v in enumerate(values):
            self._p[P_WIND_N + i] = v

    @property
    def motor_gain(self) -> tuple[float, ...]:
        """The fraction of its command each rotor (1 front, 2 right, 3 back, 4 left) turns into
        thrust: 1 whole, 0 failed off (its command is 0 into the rotor lag of eq. 17), in
        between a weak motor. Applied to the saturated commands of each :meth:`advance`;
        :meth:`reset` keeps it."""
        return (1.0,) * N_ROTORS if self._motor_gain is None else self._motor_gain

    @motor_gain.setter
    def motor_gain(self, gains) -> None:
        gains = tuple(float(g) for g in gains)
        if len(gains) != N_ROTORS or not all(0.0 <= g <= 1.0 for g in gains):
            raise ValueError(f"motor_gain must be {N_ROTORS} values in [0, 1], got {gains!r}")
        self._motor_gain = None if gains == (1.0,) * N_ROTORS else gains

    @property
    def rotor_thrust_N(self) -> list[float]:
        """The thrust each rotor produces now (the rotor-lag states T_1..T_4 of eq. 17, after the
        saturation and any motor failure), N."""
        return to_list(self._x[T1:T1 + N_ROTORS])

    @property
    def thrust_command_N(self) -> tuple[float, ...]:
        """The command held now (after quantization, before the rotor saturation)."""
        return tuple(float(c) for c in self._cmd[C_HELD:C_HELD + N_ROTORS])
