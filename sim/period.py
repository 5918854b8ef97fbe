"""One control period in one compiled call: command quantization, physics, sampling.

Calling the kernel once per period instead of once per stage keeps the cost of
crossing from Python into compiled code (about 1-2 us per call) off the
lockstep loop; see ``benchmarks/bench_sim.py``.
"""

from __future__ import annotations

from ._jit import kernel
from .digital import D_BITS, D_QUANTIZE_ON, corrupt_into, quantize_thrust
from .measurement import observe_into
from .params import C_HELD, C_NEW, P_DT, P_TMAX
from .physics import run_physics
from .state import N_ROTORS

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
    """
    if d[D_QUANTIZE_ON] != 0.0:
        quantize_thrust(cmd, C_NEW, p[P_TMAX], d[D_BITS])
    landed = run_physics(x, landed, cmd, n_late, n_steps, t0, p, gust, wind_noise)
    for i in range(N_ROTORS):
        cmd[C_HELD + i] = cmd[C_NEW + i]
    sample_into(t0 + n_steps * p[P_DT], x, cmd, gust, p, landed, normal, d, y)
    return landed
