"""The sectorpilot MAVLink dialect (SECTOR_STABILITY_STATUS, id 62000).

The dialect is ``autopilot/mavlink/message_definitions/sectorpilot.xml`` (which
includes a pinned copy of ``common.xml``); :mod:`.sectorpilot` is generated from
it by ``tools/gen_dialect.py`` (pymavlink mavgen, MAVLink 2) and committed. Never
edit the generated file by hand; tests/test_dialect.py checks it is up to date.

Three ways to use it:

1. **The codec module directly** (no global state; what the autopilot core should
   use). The generated module imports only the standard library (and ``fastcrc``
   when available), not pymavlink::

       from autopilot.mavlink.dialect import mavlink
       mav = mavlink.MAVLink(file_like, srcSystem=1, srcComponent=1)
       msg = mavlink.MAVLink_sector_stability_status_message(...)

2. **With pymavlink's mavutil, by name** -- the one call for tools::

       from autopilot.mavlink.dialect import use_dialect
       use_dialect()
       conn = mavutil.mavlink_connection(url, dialect="sectorpilot")   # or no dialect=
       conn.recv_match(type="SECTOR_STABILITY_STATUS")

3. **MAVSDK**: ``MavlinkDirect(system).load_custom_xml(xml_text())``.

How :func:`use_dialect` works (pymavlink 2.4.50 ``mavutil.set_dialect``): mavutil
resolves a dialect name with ``__import__("pymavlink.dialects.v20." + name)``
when ``MAVLINK20`` is in ``os.environ`` (``v10`` otherwise), and, when that
import fails, tries to *generate* the module into pymavlink's site-packages from
an XML file it cannot find. So :func:`use_dialect`

* sets ``os.environ["MAVLINK20"] = "1"`` so that mavutil looks in the v20
  namespace (this also makes mavutil use MAVLink 2 modules for stock dialects in
  this process and in child processes, which inherit the environment),
* registers this package's generated module as ``pymavlink.dialects.v20.sectorpilot``
  (an entry in ``sys.modules`` plus an attribute on ``pymavlink.dialects.v20``),
  so the ``__import__`` succeeds without touching site-packages, and
* unless ``make_current=False``, calls ``mavutil.set_dialect("sectorpilot")`` so
  that connections opened without ``dialect=`` use it too.

This is variant "C1" of /work/shared/reference/mavlink-dialect.md. It works the
same from an installed wheel, since it only imports this package; the XML files
are package data (needed by :func:`xml_text` / MAVSDK, not by pymavlink).

mavutil's dialect is process-global: ``mavlink_connection(dialect=...)`` changes
the module that *later* connections get; connections already open keep theirs.
"""

from __future__ import annotations

import os
import sys
from importlib import resources
from types import ModuleType

from . import sectorpilot as mavlink

__all__ = ["DIALECT", "MSG_ID", "mavlink", "use_dialect", "xml_text", "xml_path"]

DIALECT = "sectorpilot"
"""Name to pass to ``mavutil.mavlink_connection(..., dialect=DIALECT)``."""

MSG_ID = mavlink.MAVLINK_MSG_ID_SECTOR_STABILITY_STATUS

_V20 = "pymavlink.dialects.v20"


def use_dialect(make_current: bool = True) -> ModuleType:
    """Make ``dialect="sectorpilot"`` work with pymavlink's mavutil; return the module.

    Idempotent. With ``make_current`` (the default) the dialect also becomes
    mavutil's current one, like ``mavutil.set_dialect("sectorpilot")``.
    """
    os.environ["MAVLINK20"] = "1"
    import pymavlink.dialects.v20 as v20

    sys.modules[f"{_V20}.{DIALECT}"] = mavlink
    setattr(v20, DIALECT, mavlink)
    if make_current:
        from pymavlink import mavutil

        mavutil.set_dialect(DIALECT)
    return mavlink


def xml_path():
    """The dialect XML as an importlib.resources Traversable (a Path when installed normally)."""
    return resources.files("autopilot.mavlink").joinpath("message_definitions").joinpath("sectorpilot.xml")


def xml_text() -> str:
    """The dialect XML, e.g. for MAVSDK's ``MavlinkDirect.load_custom_xml`` (it ignores <include>)."""
    return xml_path().read_text(encoding="utf-8")
