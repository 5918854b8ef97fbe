"""Run a stock pymavlink tool with the sectorpilot dialect registered.

    python -m autopilot.mavlink.dialect mavlogdump --dialect sectorpilot flight.tlog

The first argument names a module in ``pymavlink.tools`` (``mavlogdump``,
``mavgraph``, ...); the rest are that tool's own arguments. Tools that take
``--dialect`` need ``--dialect sectorpilot``; the dialect is also made mavutil's
current one for tools that do not.
"""

from __future__ import annotations

import runpy
import sys

from . import use_dialect


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    tool = argv[0].removesuffix(".py")
    use_dialect()
    sys.argv = [f"{tool}.py", *argv[1:]]
    runpy.run_module(f"pymavlink.tools.{tool}", run_name="__main__", alter_sys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
