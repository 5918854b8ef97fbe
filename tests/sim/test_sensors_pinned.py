"""The sensor models' outputs pinned bit for bit: a digest of every reading of seeded runs
(every failure type on every sensor, a GPS without a fix, exact sensors). A change that is
meant to be a pure speed-up (docs/estimation.md, "Speed") must leave these digests alone;
a change of the models' numbers must say so and update them."""

from __future__ import annotations

import hashlib
import math

from sim.measurement import N_Y, Y_BODY_RATE, Y_POSITION, Y_QUATERNION, Y_SPECIFIC_FORCE, Y_VELOCITY
from sim.attitude import quaternion_from_euler
from sim.sensors import (FAILURE_DELAYED, FAILURE_GARBAGE, FAILURE_INTERMITTENT, FAILURE_OFF,
                         FAILURE_OK, FAILURE_SLOW, FAILURE_STUCK, FAILURE_WRONG, SensorParams,
                         Sensors)

SENSORS = ("gyro", "accel", "mag", "baro", "gps")
CYCLE = (FAILURE_STUCK, FAILURE_GARBAGE, FAILURE_WRONG, FAILURE_SLOW, FAILURE_DELAYED,
         FAILURE_INTERMITTENT, FAILURE_OFF, FAILURE_OK)


def encode(value, out: list[str]) -> None:
    """A canonical text of a reading: floats exactly (hex), ints, None, sequences."""
    if value is None:
        out.append("N")
    elif isinstance(value, bool):
        out.append("b1" if value else "b0")
    elif isinstance(value, int):
        out.append(f"i{value}")
    elif isinstance(value, float):
        out.append(float(value).hex())
    else:
        out.append("(")
        for v in value:
            encode(v, out)
        out.append(")")


def truth(t: float) -> list[float]:
    """A moving, turning vehicle (every signal varies)."""
    y = [0.0] * N_Y
    y[Y_POSITION] = (3.0 * math.sin(0.3 * t), 2.0 * math.cos(0.2 * t) - 2.0, -1.0 - 0.5 * math.sin(0.1 * t))
    y[Y_VELOCITY] = (0.9 * math.cos(0.3 * t), -0.4 * math.sin(0.2 * t), -0.05 * math.cos(0.1 * t))
    euler = (0.2 * math.sin(1.1 * t), 0.15 * math.cos(0.7 * t), 3.0 * math.sin(0.05 * t))
    y[6:9] = euler
    y[Y_BODY_RATE] = (0.22 * math.cos(1.1 * t), -0.1 * math.sin(0.7 * t), 0.15 * math.cos(0.05 * t))
    y[Y_SPECIFIC_FORCE] = (0.3 * math.sin(t), -0.2 * math.cos(t), -9.80665 + 0.5 * math.sin(2.0 * t))
    y[Y_QUATERNION] = quaternion_from_euler(*euler)
    return y


def digest(params: SensorParams, seed: int, steps: int, dt: float, failures: bool) -> str:
    sensors = Sensors(params, seed=seed, imu_period_s=dt)
    out: list[str] = []
    for i in range(steps):
        t = i * dt
        if failures and i >= 300:
            for j, name in enumerate(SENSORS):    # each sensor through every failure type, staggered
                getattr(sensors, name).failure = CYCLE[((i - 300) // 120 + j) % len(CYCLE)]
            sensors.gps.satellites_used = 3 if 1500 <= i < 1700 else 10
        encode(sensors.sample(t, truth(t)), out)
    encode((sensors.gyro.bias, sensors.accel.bias, sensors.baro.drift_hPa,
            sensors.gps.position_error_ned_m), out)
    return hashlib.sha256(" ".join(out).encode()).hexdigest()


def test_default_sensors_are_pinned():
    assert digest(SensorParams(), 0, 2000, 0.01, False) == (
        "0c68cc7f0b6bf10154606aef4cc786776e753cb43b67f1fbcf2f8a75b0ab0205")


def test_every_failure_type_is_pinned():
    assert digest(SensorParams(), 7, 2500, 0.01, True) == (
        "832ceca5abf26abd15e34ccc6e48b9da0791a8321321645c208ce6c599f26571")


def test_other_period_and_exact_sensors_are_pinned():
    assert digest(SensorParams(), 3, 2000, 0.004, False) == (
        "92b6ad17193cdd55d767ca62b86fc7591cf37965e619eb7c577db4a10d1cd664")
    assert digest(SensorParams.ideal(), 0, 1000, 0.01, True) == (
        "c440d25d42a688363ea27120a630c3e99ac89ee77d27be4f3a50f3f78440d38c")
