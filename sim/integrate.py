"""Fixed-step classical Runge-Kutta (RK4); knows nothing about quadrotors."""

from __future__ import annotations

from ._jit import kernel, zeros

__all__ = ["rk4_stepper"]


def rk4_stepper(f):
    """The RK4 step for ``x_dot = f(t, x, u, p)``, compiled for that ``f``.

    Returns ``rk4_step(t, x, u, dt, p) -> x(t + dt)`` with ``u`` held over the
    step. (A factory rather than an ``f`` argument: numba cannot cache a function
    that receives another compiled function as an argument.)
    """

    @kernel
    def rk4_step(t, x, u, dt, p):
        n = len(x)
        k1 = f(t, x, u, p)
        stage = zeros(n)
        for i in range(n):
            stage[i] = x[i] + 0.5 * dt * k1[i]
        k2 = f(t + 0.5 * dt, stage, u, p)
        for i in range(n):
            stage[i] = x[i] + 0.5 * dt * k2[i]
        k3 = f(t + 0.5 * dt, stage, u, p)
        for i in range(n):
            stage[i] = x[i] + dt * k3[i]
        k4 = f(t + dt, stage, u, p)
        out = zeros(n)
        h6 = dt / 6.0
        for i in range(n):
            out[i] = x[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        return out

    return rk4_step
