"""Non-ideal digital effects for verification: noise, delay, quantization, jitter.

Their magnitudes live in one place, :class:`DigitalEffects`; whether each one
is applied is decided by the effect names (:mod:`sim.effects`). The measured
signal goes truth -> noise -> quantization -> delay line; motor commands are
quantized, and with jitter a new command takes effect a random number of
physics steps late, so the simulated time stays exact.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from airframes import G_M_S2

from ._jit import kernel, vector
from .attitude import quaternion_from_euler
from .measurement import (N_SIGNALS, N_Y, Y_BODY_RATE, Y_EULER, Y_POSITION, Y_SPECIFIC_FORCE,
                          Y_VELOCITY, YE, YQ)

__all__ = ["DigitalEffects", "DelayLine", "digital_params", "corrupt_into", "quantize_thrust",
           "jitter_steps", "N_D"]

# the kernel's digital-effect vector d (see digital_params)
D_NOISE_ON, D_QUANTIZE_ON, D_BITS = 0, 1, 2
D_STD = 3                              # noise std of signal i at D_STD + i
D_STEP = D_STD + N_SIGNALS             # quantization step of signal i at D_STEP + i
N_D = D_STEP + N_SIGNALS


@dataclass(frozen=True, slots=True)
class DigitalEffects:
    """Magnitudes of the digital effects (used only when the effect is switched on).

    Noise: zero-mean Gaussian, standard deviation per signal and axis, roughly a
    motion-capture / EKF-grade state estimate and a MEMS IMU. Delay: the
    measurement delivered after a control period is the one taken
    ``delay_samples`` periods earlier. Quantization: ``quantization_bits`` over
    a symmetric range per signal (two's complement, step = range / 2^(bits-1),
    round half up); at 16 bits that is 1 cm, 1 mm/s, 96 urad, 1.07 mrad/s (PX4's
    simulated gyro, +-2000 deg/s) and 4.8 mm/s^2 (PX4's simulated accelerometer,
    +-16 g); larger values saturate, roll and yaw wrap. Motor commands are
    quantized to the same bits over [0, Tmax]. Jitter: the new motor command
    takes effect up to ``jitter_max_fraction`` of the control period late
    (uniform in whole physics steps).
    """

    noise_position_m: float = 0.01
    noise_velocity_m_s: float = 0.02
    noise_attitude_rad: float = 0.002
    noise_body_rate_rad_s: float = 0.005
    noise_specific_force_m_s2: float = 0.05
    delay_samples: int = 1
    quantization_bits: int = 16
    range_position_m: float = 327.68
    range_velocity_m_s: float = 32.768
    range_attitude_rad: float = math.pi
    range_body_rate_rad_s: float = math.radians(2000.0)
    range_specific_force_m_s2: float = 16.0 * G_M_S2
    jitter_max_fraction: float = 0.1

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"DigitalEffects.{name} must be finite and >= 0, got {value!r}")
        if not isinstance(self.delay_samples, int):
            raise ValueError("DigitalEffects.delay_samples must be an int, "
                             f"got {self.delay_samples!r}")
        if not (isinstance(self.quantization_bits, int) and 2 <= self.quantization_bits <= 52):
            raise ValueError("DigitalEffects.quantization_bits must be an int in [2, 52], "
                             f"got {self.quantization_bits!r}")
        if self.jitter_max_fraction >= 1.0:
            raise ValueError("DigitalEffects.jitter_max_fraction must be below 1, "
                             f"got {self.jitter_max_fraction!r}")

    def noise_std(self) -> np.ndarray:
        """Standard deviation of each measured signal (``N_SIGNALS`` values)."""
        return _per_signal(self.noise_position_m, self.noise_velocity_m_s, self.noise_attitude_rad,
                           self.noise_body_rate_rad_s, self.noise_specific_force_m_s2)

    def quantization_step(self) -> np.ndarray:
        """Quantization step of each measured signal (``N_SIGNALS`` values)."""
        scale = 2.0 ** -(self.quantization_bits - 1)
        return _per_signal(self.range_position_m * scale, self.range_velocity_m_s * scale,
                           self.range_attitude_rad * scale, self.range_body_rate_rad_s * scale,
                           self.range_specific_force_m_s2 * scale)


def _per_signal(position, velocity, attitude, body_rate, specific_force) -> np.ndarray:
    v = np.empty(N_SIGNALS)
    v[Y_POSITION], v[Y_VELOCITY], v[Y_EULER] = position, velocity, attitude
    v[Y_BODY_RATE], v[Y_SPECIFIC_FORCE] = body_rate, specific_force
    return v


def digital_params(digital: DigitalEffects, effects: frozenset):
    """The kernel vector ``d`` of the measurement effects that are switched on."""
    d = np.zeros(N_D)
    d[D_NOISE_ON] = 1.0 if "noise" in effects else 0.0
    d[D_QUANTIZE_ON] = 1.0 if "quantization" in effects else 0.0
    d[D_BITS] = digital.quantization_bits
    d[D_STD:D_STD + N_SIGNALS] = digital.noise_std()
    d[D_STEP:D_STEP + N_SIGNALS] = digital.quantization_step()
    return vector(d)


@kernel
def _wrap_pi(a):
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@kernel
def _quantize(v, step, half_codes, wraps):
    """``v`` on the grid ``k step``, ``k`` in ``[-half_codes, half_codes - 1]``."""
    c = float(math.floor(v / step + 0.5))
    if wraps:
        c -= 2.0 * half_codes * math.floor((c + half_codes) / (2.0 * half_codes))
    else:
        c = min(max(c, -half_codes), half_codes - 1.0)
    return c * step


@kernel
def corrupt_into(y, normal, d):
    """Write the measured signal vector into ``y[N_Y:]`` from the exact one in ``y[:N_Y]``:
    plus ``std normal`` with noise on (roll and yaw re-wrapped), then quantized with
    quantization on; the quaternion is re-derived from the measured Euler angles."""
    noise_on, quantize_on = d[D_NOISE_ON] != 0.0, d[D_QUANTIZE_ON] != 0.0
    half_codes = 2.0 ** (d[D_BITS] - 1.0)
    for i in range(N_SIGNALS):
        v = y[i] + d[D_STD + i] * normal[i] if noise_on else y[i]
        if noise_on and (i == YE or i == YE + 2):
            v = _wrap_pi(v)
        if quantize_on:
            v = _quantize(v, d[D_STEP + i], half_codes, i == YE or i == YE + 2)
        y[N_Y + i] = v
    o = N_Y + YQ
    y[o], y[o + 1], y[o + 2], y[o + 3] = quaternion_from_euler(y[N_Y + YE], y[N_Y + YE + 1],
                                                               y[N_Y + YE + 2])


@kernel
def quantize_thrust(cmd, start, Tmax_N, bits):
    """In place: the 4 thrust commands at ``cmd[start:]`` on an unsigned grid of
    ``bits`` over ``[0, Tmax]`` (round half up, saturating)."""
    top = 2.0 ** bits - 1.0
    step = Tmax_N / top
    for i in range(start, start + 4):
        cmd[i] = min(max(float(math.floor(cmd[i] / step + 0.5)), 0.0), top) * step


def jitter_steps(n_steps: int, max_fraction: float, rng: np.random.Generator) -> int:
    """How many physics steps late the new command takes effect: uniform in
    ``0 .. floor(max_fraction n_steps)``."""
    return int(rng.random() * (math.floor(max_fraction * n_steps) + 1))


class DelayLine:
    """Delivers the sample pushed ``n`` pushes ago (the first one until ``n`` are in)."""

    def __init__(self, n: int, first):
        self._buffer = deque([first] * (n + 1), maxlen=n + 1)

    def push(self, sample) -> None:
        """Append the newest sample (the oldest drops out)."""
        self._buffer.append(sample)

    @property
    def output(self):
        """The sample from ``n`` pushes ago."""
        return self._buffer[0]
