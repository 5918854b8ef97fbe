"""Airframe data shared by the autopilot and the simulator.

An airframe is a TOML file with four sections:

``[physical]``  Table I of the paper (mass, arm, yaw coefficient, rotor lag,
                maximum rotor thrust, the inertia diagonal);
``[control]``   the sample time, the Table II gains and the setpoint
                conditioning defaults;
``[paper]``     optional: the paper's Table II sector coefficients, for
                comparison in reports;
``[aero]``      optional: the simulator's aerodynamic coefficients.

Both processes read the same file, so this package depends on nothing but the
standard library, and neither ``sim`` nor ``autopilot`` has to import the
other. ``load_airframe("starmac")`` reads a built-in file,
``load_airframe("path/to/mine.toml")`` a user's. Every problem is reported as
an :class:`AirframeError` naming the file and the field.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "Aero",
    "Airframe",
    "AirframeError",
    "BUILTIN",
    "Control",
    "Paper",
    "Physical",
    "load_airframe",
    "G_M_S2",
]

G_M_S2 = 9.81
"""Gravity used by both the controller's compensation and the simulator."""

_HERE = Path(__file__).resolve().parent
BUILTIN = {"starmac": _HERE / "starmac.toml", "hummingbird": _HERE / "hummingbird.toml"}


class AirframeError(ValueError):
    """An airframe file that cannot be used, with the file and field named."""


@dataclass(frozen=True, slots=True)
class Physical:
    m_kg: float
    delta_m: float
    Kt_m: float
    tau_s: float
    Tmax_N: float
    I_b_kg_m2: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Control:
    Ts_s: float
    k_yw: float
    k_eta: float
    k_vI: float
    k_zeta: float
    v_max_m_s: float
    w_f_rad_s: float
    lead_T_s: float
    tilt_max_rad: float


@dataclass(frozen=True, slots=True)
class Paper:
    a_yw: float | None = None
    a_eta: float | None = None
    a_vI: float | None = None
    a_zeta: float | None = None


@dataclass(frozen=True, slots=True)
class Aero:
    """Aerodynamic coefficients of the simulator (``docs/aerodynamics.md``); 0 = effect absent.

    h_m: rotor plane height above the centre of gravity, m;
    k_f_rad_s_m: blade flapping angle per m/s of rotor in-plane airspeed, rad s/m;
    k_beta_Nm_rad: flapping hub stiffness, N m/rad;
    k_H_s_m: rotor drag (H-force) per newton of thrust per m/s, s/m;
    c_D_N_s2_m2: parasitic body drag coefficient, D = -c_D |v| v, N s^2/m^2.
    """

    h_m: float = 0.0
    k_f_rad_s_m: float = 0.0
    k_beta_Nm_rad: float = 0.0
    k_H_s_m: float = 0.0
    c_D_N_s2_m2: float = 0.0


@dataclass(frozen=True, slots=True)
class Airframe:
    name: str
    source: str
    physical: Physical
    control: Control
    paper: Paper
    aero: Aero


# key -> required? (False: optional, with a default computed below)
_PHYSICAL_KEYS = {k: True for k in Physical.__dataclass_fields__}
_CONTROL_KEYS = {
    "Ts_s": True, "k_yw": True, "k_eta": True, "k_vI": True, "k_zeta": True,
    "v_max_m_s": False, "w_f_rad_s": False, "lead_T_s": False, "tilt_max_rad": False,
}
_PAPER_KEYS = {k: False for k in Paper.__dataclass_fields__}
_AERO_KEYS = {k: False for k in Aero.__dataclass_fields__}
_SECTIONS = {"physical": True, "control": True, "paper": False, "aero": False}

CONTROL_DEFAULTS = {"v_max_m_s": 3.0, "w_f_rad_s": 3.0, "tilt_max_rad": math.pi / 4}
"""Conditioning defaults; ``lead_T_s`` defaults to tau_s / 4."""


def load_airframe(spec: str | Path) -> Airframe:
    """Load a built-in airframe by name or a user's airframe file by path."""
    path = BUILTIN.get(str(spec).lower(), Path(spec))
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        names = ", ".join(sorted(BUILTIN))
        raise AirframeError(f"{spec}: no such airframe file (built-in airframes: {names})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise AirframeError(f"{spec}: cannot read airframe file: {exc}") from None
    return parse_airframe(text, source=str(path))


def parse_airframe(text: str, source: str = "<string>") -> Airframe:
    """Parse and validate the TOML text of an airframe."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise AirframeError(f"{source}: not valid TOML: {exc}") from None
    check = _Checker(source)
    name = doc.pop("name", None)
    if name is not None and not isinstance(name, str):
        check.fail("name", "must be a string")
    check.keys("", doc, _SECTIONS)

    phys = doc["physical"]
    check.keys("physical", phys, _PHYSICAL_KEYS)
    for k in ("delta_m", "Kt_m"):
        if check.number("physical", k, phys[k]) == 0.0:
            check.fail(f"physical.{k}", "delta_m * Kt_m = 0: the mixer (inverse of eq. 14) "
                       "is not invertible")
    p = {k: check.positive("physical", k, phys[k]) for k in _PHYSICAL_KEYS if k != "I_b_kg_m2"}
    inertia = check.vector3("physical", "I_b_kg_m2", phys["I_b_kg_m2"])
    physical = Physical(I_b_kg_m2=inertia, **p)
    if 4.0 * physical.Tmax_N <= physical.m_kg * G_M_S2:
        check.fail("physical.Tmax_N", f"4 Tmax = {4 * physical.Tmax_N:g} N cannot lift m g = "
                   f"{physical.m_kg * G_M_S2:g} N: the vehicle cannot hover")

    ctrl = doc["control"]
    check.keys("control", ctrl, _CONTROL_KEYS)
    c = {k: check.positive("control", k, v) for k, v in ctrl.items()}
    c = {**CONTROL_DEFAULTS, "lead_T_s": physical.tau_s / 4.0, **c}
    control = Control(**c)
    if control.lead_T_s >= physical.tau_s:
        check.fail("control.lead_T_s", f"{control.lead_T_s:g} s must be below tau_s = "
                   f"{physical.tau_s:g} s for a lead compensator")
    if control.tilt_max_rad >= math.pi / 2:
        check.fail("control.tilt_max_rad", "must be below pi/2")

    paper_doc = doc.get("paper", {})
    check.keys("paper", paper_doc, _PAPER_KEYS)
    paper = Paper(**{k: check.number("paper", k, v) for k, v in paper_doc.items()})

    aero_doc = doc.get("aero", {})
    check.keys("aero", aero_doc, _AERO_KEYS)
    aero = Aero(**{k: check.non_negative("aero", k, v) for k, v in aero_doc.items()})

    return Airframe(name=name or Path(source).stem, source=source, physical=physical,
                    control=control, paper=paper, aero=aero)


class _Checker:
    """Raises AirframeError with ``file: section.key: problem``."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, problem: str):
        raise AirframeError(f"{self.source}: {field}: {problem}")

    def keys(self, section: str, table: Any, spec: dict[str, bool]) -> None:
        where = section or "top level"
        if not isinstance(table, dict):
            self.fail(section, "must be a table")
        unknown = sorted(set(table) - set(spec))
        if unknown:
            self.fail(f"{where}", f"unknown key(s) {', '.join(unknown)} "
                      f"(known: {', '.join(spec)})")
        missing = [k for k, required in spec.items() if required and k not in table]
        if missing:
            self.fail(f"{where}", f"missing key(s) {', '.join(missing)}")

    def number(self, section: str, key: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"{section}.{key}", f"must be a number, got {value!r}")
        if not math.isfinite(value):
            self.fail(f"{section}.{key}", f"must be finite, got {value!r}")
        return float(value)

    def positive(self, section: str, key: str, value: Any) -> float:
        v = self.number(section, key, value)
        if v <= 0.0:
            self.fail(f"{section}.{key}", f"must be positive, got {value!r}")
        return v

    def non_negative(self, section: str, key: str, value: Any) -> float:
        v = self.number(section, key, value)
        if v < 0.0:
            self.fail(f"{section}.{key}", f"must not be negative, got {value!r}")
        return v

    def vector3(self, section: str, key: str, value: Any) -> tuple[float, float, float]:
        if not isinstance(value, list) or len(value) != 3:
            self.fail(f"{section}.{key}", f"must be a list of 3 numbers (the diagonal), got {value!r}")
        return tuple(self.positive(section, f"{key}[{i}]", v) for i, v in enumerate(value))
