"""Batched verification flights: many vehicles in one compiled kernel.

:func:`~verification.batch.fly.fly_batch` flies a list of
:class:`~verification.batch.fly.BatchVehicle` (controller parameters, plant, seed, wind)
through one flight and returns, for each, what :func:`verification.run.run_verification`
returns for the same inputs (:class:`~verification.batch.fly.BatchFlight`). The kernel
(:mod:`verification.batch.kernel`) needs numba (:data:`~verification.batch._jit.AVAILABLE`).
"""
