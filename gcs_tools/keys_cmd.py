"""``sectorpilot keys``: the vehicle's MAVLink 2 signing key (docs/security.md).

``create FILE`` writes a new random 32-byte key as 64 hex digits with mode 0600
(``--passphrase`` reads a passphrase on standard input instead and stores its
SHA-256, the key MAVProxy's ``signing setup PASSPHRASE`` uses); ``show FILE``
prints the key in hex for a ground station that takes a raw key (QGroundControl,
pymavlink's ``setup_signing(bytes.fromhex(...))``); ``info FILE`` prints only its
fingerprint and the saved timestamp, safe to paste anywhere.
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "keys", help="create and inspect the vehicle's MAVLink 2 signing key",
        description="Create and inspect the signing key file that `python -m autopilot "
                    "--signing-key FILE` and `sectorpilot sitl --signing-key FILE` use: 32 bytes "
                    "as 64 hex digits, readable by its owner only (mode 0600).")
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    create = actions.add_parser("create", help="write a new key (random, or from a passphrase)")
    create.add_argument("file", type=Path, metavar="FILE")
    create.add_argument("--passphrase", action="store_true",
                        help="read a passphrase from standard input and store its SHA-256 (the key "
                             "of MAVProxy's `signing setup PASSPHRASE`); default: 32 random bytes")
    create.add_argument("--force", action="store_true",
                        help="replace an existing key (its timestamps file is kept: they only grow)")
    show = actions.add_parser("show", help="print the key in hex (for a ground station)")
    show.add_argument("file", type=Path, metavar="FILE")
    info = actions.add_parser("info", help="print the key's fingerprint and saved timestamp, not the key")
    info.add_argument("file", type=Path, metavar="FILE")
    p.set_defaults(run=run)


def _read_passphrase() -> str:
    if sys.stdin.isatty():
        import getpass
        return getpass.getpass("passphrase: ")
    return sys.stdin.readline().rstrip("\r\n")


def _load(path: Path) -> bytes:
    from autopilot.mavlink.signing import SigningError, load_key

    from .cli import UsageError
    try:
        key = load_key(path)
    except SigningError as exc:
        raise UsageError(str(exc)) from None
    if key is None:
        raise UsageError(f"{path} does not exist (create it with `sectorpilot keys create {path}`)")
    return key


def run(args: argparse.Namespace) -> int:
    from autopilot.mavlink import signing

    from .cli import UsageError
    path = args.file
    if args.action == "create":
        if path.exists() and not args.force:
            raise UsageError(f"{path} exists; --force replaces it (every ground station then "
                             "needs the new key)")
        if not path.parent.is_dir():
            raise UsageError(f"no directory {path.parent} for {path}")
        if args.passphrase:
            passphrase = _read_passphrase()
            if not passphrase:
                raise UsageError("empty passphrase")
            key = signing.key_from_passphrase(passphrase)
        else:
            key = os.urandom(signing.KEY_BYTES)
        try:
            signing.write_key(path, key)
        except OSError as exc:
            raise UsageError(f"cannot write {path}: {exc.strerror}") from None
        print(f"{path}: new signing key, fingerprint {signing.fingerprint(key)}")
    elif args.action == "show":
        print(_load(path).hex())
    else:
        key = _load(path)
        print(f"fingerprint  {signing.fingerprint(key)}")
        stamps = signing.timestamps_path(path)
        try:
            saved = signing.Signing(path).saved_timestamp
        except signing.SigningError as exc:
            raise UsageError(str(exc)) from None
        if saved:
            when = datetime.datetime.fromtimestamp(saved / 100_000 + signing.EPOCH_2015_S,
                                                   datetime.timezone.utc)
            print(f"timestamps   {stamps}: last {saved} ({when:%Y-%m-%d %H:%M:%S} UTC)")
        else:
            print(f"timestamps   {stamps}: none saved yet")
    return 0
