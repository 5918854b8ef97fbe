"""State estimation as a pure library: an error-state EKF on the IMU, aided by GNSS,
barometer and magnetometer, with PX4 EKF2's parameters, gates and status flags.

Like :mod:`autopilot.core`, nothing here opens a socket, reads a clock or configures
logging: every sample comes in with its time (``docs/estimation.md``).

The configuration and status types import only numpy; :class:`Estimator` (and
``NUMBA``) load the filter and with it numba, on first use, so that building the
parameter table does not cost a process numba's memory.
"""

from .config import HGT_REF_BARO, HGT_REF_GNSS, EstimatorConfig, EstimatorConstants
from .status import EstimatorFlags, EstimatorStatus, GpsFix, SensorHealth

__all__ = ["NUMBA", "HGT_REF_BARO", "HGT_REF_GNSS", "Estimator", "EstimatorConfig",
           "EstimatorConstants", "EstimatorStatus", "EstimatorFlags", "GpsFix", "SensorHealth"]


def __getattr__(name: str):
    if name == "Estimator":
        from .ekf import Estimator
        return Estimator
    if name == "NUMBA":
        from ._jit import NUMBA
        return NUMBA
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
