"""Ground-station client tests: the SITL fixtures of tests/sitl, shared."""

from tests.sitl.conftest import free_udp_port, recv, sitl_options, start_sitl  # noqa: F401
