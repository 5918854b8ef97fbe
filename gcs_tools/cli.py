"""The ``sectorpilot`` command line.

Each subcommand lives in its own module with ``add_parser(subparsers)`` and a
``run(args) -> int``. Bad input (a file, an option) is reported in one line
on stderr with exit status 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import sys

from . import sitl_cmd, verify_cmd

SUBCOMMANDS = (sitl_cmd, verify_cmd)


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sectorpilot",
        description="Ground-side tools for the sectorpilot SITL quadrotor autopilot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except UsageError as exc:
        print(f"sectorpilot {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"sectorpilot {args.command}: interrupted", file=sys.stderr)
        return 130
