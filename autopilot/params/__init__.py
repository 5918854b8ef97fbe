"""The parameter table: every tunable value declared once.

The same declarations feed the controller (:meth:`ParamStore.controller_config`),
the MAVLink parameter protocol and ``docs/params.md``.
"""

from .definitions import param_definitions
from .schema import ParamDef, ParamError
from .store import ParamStore

__all__ = ["ParamDef", "ParamError", "ParamStore", "param_definitions"]
