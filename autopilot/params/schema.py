"""What a parameter is."""

from __future__ import annotations

from dataclasses import dataclass

PARAM_ID_MAX = 16
"""MAVLink's param_id is a 16-character field."""


class ParamError(ValueError):
    """A parameter value that was refused, with the reason."""


@dataclass(frozen=True, slots=True)
class ParamDef:
    name: str               # MAVLink param_id, at most 16 characters
    type: type              # float (REAL32) or int (INT32)
    default: float | int
    min: float | int
    max: float | int
    unit: str
    description: str
    group: str
    target: str             # the ControllerConfig or monitor field it sets
    values: tuple[int, ...] | None = None      # INT32 enums with gaps: the values allowed

    def __post_init__(self):
        if not 0 < len(self.name) <= PARAM_ID_MAX:
            raise ValueError(f"parameter name {self.name!r} must have 1..{PARAM_ID_MAX} characters")
        if self.type not in (float, int):
            raise ValueError(f"{self.name}: type must be float or int")
        if not self.min <= self.default <= self.max:
            raise ValueError(f"{self.name}: default {self.default} outside [{self.min}, {self.max}]")
        if self.values is not None and self.default not in self.values:
            raise ValueError(f"{self.name}: default {self.default} not one of {self.values}")

    def check(self, value: object) -> float | int:
        """The value converted to this parameter's type, or ParamError saying why not."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(f"{self.name}: expected a number, got {value!r}")
        if value != value or value in (float("inf"), float("-inf")):
            raise ParamError(f"{self.name}: {value} is not a finite number")
        if self.type is int:
            if value != int(value):
                raise ParamError(f"{self.name}: expected an integer, got {value}")
            value = int(value)
        else:
            value = float(value)
        if not self.min <= value <= self.max:
            raise ParamError(f"{self.name}: {value:g} is outside [{self.min:g}, {self.max:g}] {self.unit}".rstrip())
        if self.values is not None and value not in self.values:
            raise ParamError(f"{self.name}: {value} is not one of {', '.join(map(str, self.values))}")
        return value
