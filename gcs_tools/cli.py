"""The ``sectorpilot`` command line.

Each subcommand lives in its own module ``gcs_tools/<name>_cmd.py`` with
``add_parser(subparsers)`` (which sets ``run``) and is found by that name.
Bad input (a file, an option) is reported in one line on stderr with exit
status 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from pathlib import Path


def _subcommands():
    names = sorted(m.name for m in pkgutil.iter_modules([str(Path(__file__).parent)])
                   if m.name.endswith("_cmd"))
    return [importlib.import_module(f"{__package__}.{name}") for name in names]


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


def read_text(path: Path) -> str:
    """A UTF-8 input file's text; a missing or unreadable file is a UsageError."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UsageError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"{path}: cannot read: {exc}") from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sectorpilot",
        description="Ground-side tools for the sectorpilot SITL quadrotor autopilot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in _subcommands():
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
