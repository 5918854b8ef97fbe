"""How the suite runs in parallel (docs/testing.md).

``make test`` and a plain ``python -m pytest`` run the suite on pytest-xdist workers
(``-n auto --dist loadgroup`` in pyproject.toml; ``-n 0`` runs it in one process). Two kinds of test share the two cores:

- **SITL tests** (``tests/clients``, ``tests/gcs``, ``tests/sitl``): a simulator, an autopilot
  and a client that wait for each other in wall time. They are spread over the workers.
- **CPU tests** (everything else: the control law, the simulator's physics, the verification
  flights, the batch kernel, the campaigns, the fuzzers): bound by the CPU, indifferent to the
  wall clock. They form one xdist group, so they run one after another on one worker, and that
  worker runs them at a lower priority (:data:`CPU_NICE`): they take the CPU the SITL tests
  leave, and never the time a SITL client needs to answer its vehicle.

A test module under the SITL folders that only computes (a verification flight through the
command line, a report) says so with ``pytestmark = pytest.mark.cpu``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.warm_kernels import KERNELS

# Bytecode caches on, for this run and the processes it starts (PYTHONDONTWRITEBYTECODE may be
# set in the environment): without them every worker rewrites the asserts of every test module
# again (~15 s of CPU each) and every SITL process compiles its modules, the generated dialect
# among them, from source at each start.
sys.dont_write_bytecode = False
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)

# The Ctrl-C some tests send (SIGINT to `sectorpilot sitl`, to `sectorpilot monitor` through a
# terminal) must reach the processes they start even when the suite itself was started with
# SIGINT ignored (`make test &` in a shell without job control): a child inherits an ignored
# signal, and Python then never raises KeyboardInterrupt. A handler is not inherited.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

SITL_FOLDERS = ("clients", "gcs", "sitl")
"""The folders of tests whose processes wait for each other in wall time."""

CPU_GROUP = "cpu"

WARM_TIMEOUT_S = 300.0

CPU_NICE = 10
"""The CPU tests' worker's niceness (a SITL test's processes, at 0, get the CPU first)."""

WORKERS_PER_CORE = 2
"""``-n auto``: workers per core (docs/testing.md, measured on the 2-core machine: one runs
the CPU tests, the others SITL tests, which wait more than they compute)."""


def pytest_xdist_auto_num_workers(config) -> int:
    return max(2, WORKERS_PER_CORE * len(os.sched_getaffinity(0)))


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session) -> None:
    """Before the workers start (or the tests, in one process): the numba kernels compiled into
    their caches, the three at once (tests/warm_kernels.py). A failure here is the kernels'
    own tests' to report."""
    if os.environ.get("PYTEST_XDIST_WORKER") or session.config.option.collectonly:
        return
    root = Path(__file__).resolve().parent.parent
    procs = [subprocess.Popen([sys.executable, "-m", "tests.warm_kernels", kernel], cwd=root,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for kernel in KERNELS]
    for proc in procs:
        try:
            proc.wait(WARM_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "cpu: a test that only computes, wherever it lives "
                                       "(run in the CPU group at a lower priority)")


def is_cpu_test(item) -> bool:
    parts = Path(str(item.path)).resolve().relative_to(Path(__file__).resolve().parent).parts
    return item.get_closest_marker("cpu") is not None or parts[0] not in SITL_FOLDERS


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        if is_cpu_test(item):
            item.add_marker(pytest.mark.xdist_group(CPU_GROUP))


_niced = False


def pytest_runtest_setup(item) -> None:
    """On an xdist worker, a CPU test lowers the worker's priority (once); a SITL test that the
    worker gets afterwards raises it again where the system allows (root)."""
    global _niced
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return
    cpu = is_cpu_test(item)
    if cpu and not _niced:
        os.setpriority(os.PRIO_PROCESS, 0, CPU_NICE)
        _niced = True
    elif not cpu and _niced:
        try:
            os.setpriority(os.PRIO_PROCESS, 0, 0)
            _niced = False
        except PermissionError:
            pass
