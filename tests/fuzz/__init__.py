"""Fuzz tests. Hypothesis profiles: bounded and reproducible in the suite (``derandomize``:
the same examples every run, seconds in all), wider by hand with ``HYPOTHESIS_PROFILE=deep``
(random examples, 5000 per test). Loaded on import, so the SITL fuzz test
(tests/sitl/test_fuzz.py, which imports :mod:`.frames`) runs under the same profile."""

import os

from hypothesis import HealthCheck, settings

_SLOW_OK = [HealthCheck.too_slow, HealthCheck.data_too_large]
settings.register_profile("suite", max_examples=100, deadline=None, derandomize=True,
                          suppress_health_check=_SLOW_OK)
settings.register_profile("deep", max_examples=5000, deadline=None, suppress_health_check=_SLOW_OK)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "suite"))
