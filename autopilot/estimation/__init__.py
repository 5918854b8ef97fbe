"""State estimation as a pure library: an error-state EKF on the IMU, aided by GNSS,
barometer and magnetometer, with PX4 EKF2's parameters, gates and status flags.

Like :mod:`autopilot.core`, nothing here opens a socket, reads a clock or configures
logging: every sample comes in with its time (``docs/estimation.md``).
"""

from ._jit import NUMBA
from .config import HGT_REF_BARO, HGT_REF_GNSS, EstimatorConfig, EstimatorConstants
from .ekf import Estimator
from .status import EstimatorStatus, EstimatorFlags, GpsFix, SensorHealth

__all__ = ["NUMBA", "HGT_REF_BARO", "HGT_REF_GNSS", "Estimator", "EstimatorConfig",
           "EstimatorConstants", "EstimatorStatus", "EstimatorFlags", "GpsFix", "SensorHealth"]
