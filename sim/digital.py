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

from ._jit import kernel, vector, zeros
from .attitude import quaternion_from_euler
from .measurement import (N_SIGNALS, N_Y, Y_BODY_RATE, Y_EULER, Y_POSITION, Y_SPECIFIC_FORCE,
                          Y_VELOCITY, YE, YQ)

__all__ = ["DigitalEffects", "DelayLine", "corrupt", "quantize_thrust", "jitter_steps"]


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
            raise ValueError(f"DigitalEffects.delay_samples must be an int, got {self.delay_samples!r}")
        if not (isinstance(self.quantization_bits, int) and 2 <= self.quantization_bits <= 52):
            raise ValueError("DigitalEffects.quantization_bits must be an int in [2, 52], "
                             f"got {self.quantization_bits!r}")
        if self.jitter_max_fraction >= 1.0:
            raise ValueError("DigitalEffects.jitter_max_fraction must be below 1, "
                             f"got {self.jitter_max_fraction!r}")

    def noise_std(self):
        """Standard deviation of each measured signal (kernel vector of ``N_SIGNALS``)."""
        return _per_signal(self.noise_position_m, self.noise_velocity_m_s, self.noise_attitude_rad,
                           self.noise_body_rate_rad_s, self.noise_specific_force_m_s2)

    def quantization_step(self):
        """Quantization step of each measured signal (kernel vector of ``N_SIGNALS``)."""
        scale = 2.0 ** -(self.quantization_bits - 1)
        return _per_signal(self.range_position_m * scale, self.range_velocity_m_s * scale,
                           self.range_attitude_rad * scale, self.range_body_rate_rad_s * scale,
                           self.range_specific_force_m_s2 * scale)


def _per_signal(position, velocity, attitude, body_rate, specific_force):
    v = np.empty(N_SIGNALS)
    v[Y_POSITION], v[Y_VELOCITY], v[Y_EULER] = position, velocity, attitude
    v[Y_BODY_RATE], v[Y_SPECIFIC_FORCE] = body_rate, specific_force
    return vector(v)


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
def corrupt(y, normal, std, step, half_codes, noise_on, quantize_on):
    """The measured signal vector: ``y`` plus ``std normal`` if ``noise_on`` (roll
    and yaw re-wrapped), then quantized if ``quantize_on``; the quaternion is
    re-derived from the measured Euler angles."""
    m = zeros(N_Y)
    for i in range(N_SIGNALS):
        m[i] = y[i] + std[i] * normal[i] if noise_on else y[i]
    if noise_on:
        m[YE] = _wrap_pi(m[YE])
        m[YE + 2] = _wrap_pi(m[YE + 2])
    if quantize_on:
        for i in range(N_SIGNALS):
            wraps = i == YE or i == YE + 2
            m[i] = _quantize(m[i], step[i], half_codes, wraps)
    m[YQ], m[YQ + 1], m[YQ + 2], m[YQ + 3] = quaternion_from_euler(m[YE], m[YE + 1], m[YE + 2])
    return m


@kernel
def quantize_thrust(cmd, Tmax_N, bits):
    """In place: thrust commands on an unsigned grid of ``bits`` over ``[0, Tmax]``
    (round half up, saturating)."""
    top = 2.0 ** bits - 1.0
    step = Tmax_N / top
    for i in range(len(cmd)):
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
