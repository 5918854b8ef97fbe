"""The ground-tool tests' shared vehicles (tests/gcs/ground.py)."""

from .ground import gcs_listener, vehicle  # noqa: F401 (fixtures)
