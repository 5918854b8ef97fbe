"""The ``sectorpilot`` command line."""

import sys


def main(argv=None) -> int:
    print("sectorpilot: no subcommands yet", file=sys.stderr)
    return 2
