"""One control period in one compiled call: command quantization, physics, sampling.

Calling the kernel once per period instead of once per stage keeps the cost of
crossing from Python into compiled code (about 1-2 us per call) off the
lockstep loop; see ``benchmarks/bench_sim.py``.
"""

from __future__ import annotations

from ._jit import kernel, zeros
from .attitude import ned_to_body
from .digital import D_BITS, D_QUANTIZE_ON, corrupt_into, quantize_thrust
from .measurement import YF, observe_into
from .params import C_HELD, C_NEW, P_DT, P_TMAX
from .physics import run_physics
from .state import N_ROTORS, QW, QX, QY, QZ

__all__ = ["run_period", "sample_into"]


@kernel
def sample_into(t, x, cmd, gust, p, landed, normal, d, y):
    """Write the exact (``y[:N_Y]``) and measured (``y[N_Y:]``) signal vectors."""
    observe_into(t, x, cmd, gust, p, landed, y)
    corrupt_into(y, normal, d)


@kernel
def run_period(x, landed, cmd, n_late, n_steps, t0, p, d, gust, wind_noise, normal, y):
    """Advance one control period of ``n_steps`` physics steps and sample the end state.

    The new command ``cmd[C_NEW:]`` is quantized (if on), takes effect after
    ``n_late`` steps (jitter), and becomes the held one ``cmd[C_HELD:]``. ``x``,
    ``cmd``, ``gust`` and ``y`` are updated in place (see :func:`run_physics`,
    :func:`sample_into`); returns the ground contact at the end.

    A touchdown in the period stops the vehicle within one physics step; the sampled
    specific force then carries that impulse, the velocity change over the period
    (``R^T dv / period``), as an IMU's integrated delta velocity does: without it the
    accelerometer would say the vehicle never stopped.
    """
    if d[D_QUANTIZE_ON] != 0.0:
        quantize_thrust(cmd, C_NEW, p[P_TMAX], d[D_BITS])
    dv = zeros(3)
    landed = run_physics(x, landed, cmd, n_late, n_steps, t0, p, gust, wind_noise, dv)
    for i in range(N_ROTORS):
        cmd[C_HELD + i] = cmd[C_NEW + i]
    t = t0 + n_steps * p[P_DT]
    observe_into(t, x, cmd, gust, p, landed, y)
    if dv[0] != 0.0 or dv[1] != 0.0 or dv[2] != 0.0:
        s = 1.0 / (n_steps * p[P_DT])
        fx, fy, fz = ned_to_body(x[QW], x[QX], x[QY], x[QZ], s * dv[0], s * dv[1], s * dv[2])
        y[YF] += fx
        y[YF + 1] += fy
        y[YF + 2] += fz
    corrupt_into(y, normal, d)
    return landed
