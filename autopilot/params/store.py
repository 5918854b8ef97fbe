"""Validated parameter values, and what the control law is built from them."""

from __future__ import annotations

import dataclasses

from airframes import Airframe

from ..core.config import ControllerConfig
from ..core.stability import Loop, StabilityMonitor
from .definitions import PARAM_ALIASES, param_definitions
from .schema import ParamDef, ParamError

_EPS_TARGETS = {Loop.ANGULAR_MOMENTUM: "eps_yw", Loop.ATTITUDE: "eps_eta",
                Loop.VELOCITY: "eps_vI", Loop.POSITION: "eps_zeta"}


class ParamStore:
    """The current value of every parameter of one airframe, in table order."""

    def __init__(self, airframe: Airframe):
        self.airframe = airframe
        self.definitions: tuple[ParamDef, ...] = param_definitions(airframe)
        self._by_name = {d.name: d for d in self.definitions}
        self._values = {d.name: d.default for d in self.definitions}
        canonical = {name: PARAM_ALIASES.get(name, name) for name in self._by_name}
        self._same_value = {name: tuple(n for n in self._by_name if canonical[n] == canonical[name])
                            for name in self._by_name}

    def __contains__(self, name: str) -> bool:
        return name in self._by_name

    def __len__(self) -> int:
        return len(self.definitions)

    def definition(self, name: str) -> ParamDef:
        try:
            return self._by_name[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name!r}") from None

    def index(self, name: str) -> int:
        return self.definitions.index(self.definition(name))

    def get(self, name: str) -> float | int:
        return self._values[self.definition(name).name]

    def set(self, name: str, value: object) -> float | int:
        """Validate and store a value (under each of its names, :data:`PARAM_ALIASES`); raise
        ParamError (value unchanged) if refused."""
        checked = self.definition(name).check(value)
        for same in self._same_value[name]:
            self._values[same] = checked
        return checked

    def names_of(self, name: str) -> tuple[str, ...]:
        """Every name this parameter's value goes by: ``name`` first, then its aliases."""
        self.definition(name)
        return (name,) + tuple(n for n in self._same_value[name] if n != name)

    def candidate(self, name: str, value: object) -> dict[str, float | int]:
        """All values as they would be after this change (validated, not stored)."""
        checked = self.definition(name).check(value)
        return {**self._values, **{same: checked for same in self._same_value[name]}}

    def controller_config(self, values: dict[str, float | int] | None = None) -> ControllerConfig:
        values = self._values if values is None else values
        config_fields = ControllerConfig.field_names()
        fields = {d.target: values[d.name] for d in self.definitions if d.target in config_fields}
        fields["lead_enabled"] = bool(fields["lead_enabled"])
        return ControllerConfig.from_airframe(self.airframe, **fields)

    def build(self, config_class, values: dict[str, float | int] | None = None):
        """A frozen config dataclass from the parameters whose targets are its fields
        (fields no parameter sets keep their defaults)."""
        values = self._values if values is None else values
        names = {f.name for f in dataclasses.fields(config_class)}
        return config_class(**{d.target: values[d.name] for d in self.definitions
                               if d.target in names})

    def by_target(self, target: str) -> float | int:
        """The value of the parameter that sets ``target`` (a config or monitor field)."""
        for d in self.definitions:
            if d.target == target:
                return self._values[d.name]
        raise KeyError(target)

    def monitor_settings(self) -> tuple[dict[Loop, float], float]:
        """(eps_min per loop, window time constant) of the sector monitor."""
        return ({loop: self.by_target(target) for loop, target in _EPS_TARGETS.items()},
                self.by_target("window_s"))

    def stability_monitor(self) -> StabilityMonitor:
        return StabilityMonitor(self.airframe.control.Ts_s, *self.monitor_settings())
