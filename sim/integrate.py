"""Fixed-step classical Runge-Kutta (RK4); knows nothing about quadrotors."""

from __future__ import annotations

from ._jit import kernel, zeros

__all__ = ["rk4_stepper", "rk4_workspace"]


@kernel
def rk4_workspace(n):
    """Work vectors for :func:`rk4_stepper` steps of an ``n``-state system."""
    return (zeros(n), zeros(n), zeros(n), zeros(n), zeros(n))


def rk4_stepper(f_into):
    """The RK4 step for ``x_dot = f(t, x, u, p)``, compiled for that ``f``.

    ``f_into(t, x, u, p, xdot)`` writes the derivative into ``xdot``. Returns
    ``rk4_step(t, x, u, dt, p, work)``, which advances ``x`` in place to
    ``x(t + dt)`` with ``u`` held over the step; ``work`` comes from
    :func:`rk4_workspace` (so a step allocates nothing). A factory rather than an
    ``f`` argument: numba cannot cache a function that receives another compiled
    function as an argument.
    """

    @kernel
    def rk4_step(t, x, u, dt, p, work):
        k1, k2, k3, k4, stage = work
        n = len(x)
        f_into(t, x, u, p, k1)
        for i in range(n):
            stage[i] = x[i] + 0.5 * dt * k1[i]
        f_into(t + 0.5 * dt, stage, u, p, k2)
        for i in range(n):
            stage[i] = x[i] + 0.5 * dt * k2[i]
        f_into(t + 0.5 * dt, stage, u, p, k3)
        for i in range(n):
            stage[i] = x[i] + dt * k3[i]
        f_into(t + dt, stage, u, p, k4)
        h6 = dt / 6.0
        for i in range(n):
            x[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])

    return rk4_step
