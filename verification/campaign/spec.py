"""A campaign spec (TOML): what to fly, which parameters to perturb and how; the plan of flights.

::

    name = "hummingbird-mass"         # default: the file's stem
    airframe = "hummingbird"          # built-in name or a TOML file (relative to the spec)
    flights = ["paper"]               # built-in names or CSV files (relative to the spec)
    effects = "none"                  # "all", "none", "flapping,drag", or a list of names
    samples = 100                     # random draws per grid point (default 1)
    seed = 0
    batch = 64                        # flights per Dask task (default 64)
    physics_rate_hz = 1000.0

    [parameters.m_kg]                 # exactly one of uniform, normal, grid
    uniform = [-0.2, 0.2]             # low, high
    relative = true                   # value = nominal (1 + x); default false: x is the value

    [parameters.k_zeta]
    grid = [1.0, 1.5, 2.0]            # or {start = 1.0, stop = 2.0, num = 5}

    [parameters.tau_s]
    normal = [0.0, 0.25]              # mean, standard deviation

The flights are every combination of the flights, the grid values (in the spec's order)
and ``samples`` samples. Flight ``index`` = (flight, grid point, sample), sample fastest.
Sample ``s`` draws its random parameters (in the spec's order) and its simulator seed
(wind, noise, jitter) from ``SeedSequence([seed, s])``: the same at every grid point and in
every flight (common random numbers: a map over the grid compares the same perturbed
plants), and independent of how the flights are split over batches and workers.

Every problem raises :class:`SpecError` with a one-line message naming what is wrong.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from airframes import Airframe, AirframeError, load_airframe

SPEC_KEYS = ("name", "airframe", "flights", "flight", "effects", "samples", "seed", "batch",
             "physics_rate_hz", "parameters")
DISTRIBUTIONS = ("uniform", "normal", "grid")
DEFAULT_BATCH = 64


class SpecError(ValueError):
    """A campaign spec that cannot be flown, with the reason in one line."""


@dataclass(frozen=True)
class Perturbable:
    """A parameter a campaign can draw: where it lives and what values it may take."""

    name: str
    target: str             # "plant", "aero", "wind", "digital" or "controller"
    unit: str
    what: str
    field: str = ""         # the dataclass field or the ParamStore name
    positive: bool = False  # must be > 0 (else: >= 0 where nonnegative, else any finite)
    nonnegative: bool = False
    integer: bool = False


def _perturbables() -> dict[str, Perturbable]:
    P = Perturbable
    table = [
        P("m_kg", "plant", "kg", "mass", "m_kg", positive=True),
        P("I_b_kg_m2", "plant", "x nominal", "inertia diagonal, the factor on all three (relative only)",
          "I_b_kg_m2", positive=True),
        P("I_xx_kg_m2", "plant", "kg m^2", "roll inertia", "I_b_kg_m2", positive=True),
        P("I_yy_kg_m2", "plant", "kg m^2", "pitch inertia", "I_b_kg_m2", positive=True),
        P("I_zz_kg_m2", "plant", "kg m^2", "yaw inertia", "I_b_kg_m2", positive=True),
        P("tau_s", "plant", "s", "rotor lag time constant", "tau_s", positive=True),
        P("Kt_m", "plant", "m", "yaw (torque/thrust) coefficient", "Kt_m", positive=True),
        P("Tmax_N", "plant", "N", "maximum rotor thrust", "Tmax_N", positive=True),
        P("delta_m", "plant", "m", "arm length", "delta_m", positive=True),
        P("h_m", "aero", "m", "rotor plane height above the CG", "h_m"),
        P("k_f_rad_s_m", "aero", "rad s/m", "blade flapping per m/s", "k_f_rad_s_m", nonnegative=True),
        P("k_beta_Nm_rad", "aero", "N m/rad", "flapping hub stiffness", "k_beta_Nm_rad",
          nonnegative=True),
        P("k_H_s_m", "aero", "s/m", "rotor drag per N per m/s", "k_H_s_m", nonnegative=True),
        P("c_D_N_s2_m2", "aero", "N s^2/m^2", "body drag", "c_D_N_s2_m2", nonnegative=True),
        P("wind_n_m_s", "wind", "m/s", "mean wind, north", "0"),
        P("wind_e_m_s", "wind", "m/s", "mean wind, east", "1"),
        P("wind_d_m_s", "wind", "m/s", "mean wind, down", "2"),
        P("gust_std_m_s", "wind", "x default", "gust standard deviations, the factor on all three "
          "(relative only)",
          "gust_std_ned_m_s", nonnegative=True),
        P("gust_tau_s", "wind", "s", "gust correlation time", "gust_tau_s", positive=True),
        P("k_yw", "controller", "1/s", "angular momentum loop gain", "ATT_K_YW"),
        P("k_eta", "controller", "N m s/rad", "attitude loop gain", "ATT_K_ETA"),
        P("k_vI", "controller", "N s/m", "inertial velocity loop gain", "POS_K_VI"),
        P("k_zeta", "controller", "1/s", "position loop gain", "POS_K_ZETA"),
        P("v_max_m_s", "controller", "m/s", "setpoint rate limit", "SP_V_MAX"),
        P("w_f_rad_s", "controller", "rad/s", "setpoint filter frequency", "SP_W_F"),
        P("lead_T_s", "controller", "s", "lead compensator pole", "LEAD_T"),
        P("tilt_max_rad", "controller", "rad", "sigma_c tilt limit", "TILT_MAX"),
    ]
    digital = {"noise_position_m": "m", "noise_velocity_m_s": "m/s", "noise_attitude_rad": "rad",
               "noise_body_rate_rad_s": "rad/s", "noise_specific_force_m_s2": "m/s^2"}
    table += [P(name, "digital", unit, "measurement noise standard deviation", name, nonnegative=True)
              for name, unit in digital.items()]
    table += [P("quantization_bits", "digital", "bit", "quantization resolution", "quantization_bits",
                integer=True),
              P("jitter_max_fraction", "digital", "", "largest command jitter, fraction of Ts",
                "jitter_max_fraction", nonnegative=True)]
    return {p.name: p for p in table}


PERTURBABLE = _perturbables()
VECTOR_SCALED = {"I_b_kg_m2", "gust_std_m_s"}     # relative only: scales the three components


@dataclass(frozen=True)
class ParameterSpec:
    """One perturbed parameter: its distribution and the nominal value it is relative to."""

    name: str
    distribution: str              # uniform | normal | grid
    args: tuple[float, ...]        # (low, high) | (mean, std) | grid values
    relative: bool
    nominal: float

    def value(self, x: float) -> float:
        return self.nominal * (1.0 + x) if self.relative else x

    @property
    def is_grid(self) -> bool:
        return self.distribution == "grid"

    def grid_values(self) -> list[float]:
        return [self.value(x) for x in self.args]

    def describe(self) -> str:
        what = {"uniform": "uniform [{}, {}]", "normal": "normal (mean {}, std {})",
                "grid": "grid [{}]"}[self.distribution]
        args = ([", ".join(f"{a:g}" for a in self.args)] if self.is_grid
                else [f"{a:g}" for a in self.args])
        text = what.format(*args)
        return f"{text}, relative to {self.nominal:g}" if self.relative else text

    def to_json(self) -> dict:
        p = PERTURBABLE[self.name]
        return {"distribution": self.distribution, "args": list(self.args), "relative": self.relative,
                "nominal": self.nominal, "unit": p.unit, "target": p.target,
                **({"values": self.grid_values()} if self.is_grid else {})}


@dataclass(frozen=True)
class FlightJob:
    """One flight of the plan: where it is in the campaign and the parameter values it flies."""

    index: int
    flight: str
    grid_point: int
    sample: int
    seed: int
    values: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    source: str
    airframe: Airframe
    airframe_source: str
    flight_sources: tuple[str, ...]      # as given (name or resolved path)
    effects: frozenset[str]
    samples: int
    seed: int
    batch: int
    physics_rate_hz: float
    parameters: tuple[ParameterSpec, ...]
    fingerprint_text: str = ""            # what the fingerprint hashes

    @property
    def grid(self) -> tuple[ParameterSpec, ...]:
        return tuple(p for p in self.parameters if p.is_grid)

    @property
    def random(self) -> tuple[ParameterSpec, ...]:
        return tuple(p for p in self.parameters if not p.is_grid)

    @property
    def grid_points(self) -> int:
        return math.prod(len(p.args) for p in self.grid)

    @property
    def n_flights(self) -> int:
        return len(self.flight_sources) * self.grid_points * self.samples

    @property
    def fingerprint(self) -> str:
        return hashlib.sha256(self.fingerprint_text.encode()).hexdigest()

    def flights(self):
        """The flights by name (loaded: autopilot.flights.Flight)."""
        from autopilot.flights import load_flight
        return [load_flight(src) for src in self.flight_sources]

    def flight_names(self) -> list[str]:
        return [Path(src).stem if src not in _builtin_flights() else src for src in self.flight_sources]

    def sample_draws(self, s: int) -> tuple[int, dict[str, float]]:
        """Sample ``s``: its simulator seed and its random parameters' values."""
        draws_ss, sim_ss = np.random.SeedSequence([self.seed, s]).spawn(2)
        rng = np.random.default_rng(draws_ss)
        values = {}
        for p in self.random:
            x = rng.uniform(*p.args) if p.distribution == "uniform" else rng.normal(*p.args)
            values[p.name] = p.value(float(x))
        return int(sim_ss.generate_state(1)[0]), values

    def plan(self) -> list[FlightJob]:
        """Every flight of the campaign, in index order (values checked: SpecError)."""
        samples = [self.sample_draws(s) for s in range(self.samples)]
        for s, (_, values) in enumerate(samples):
            for name, value in values.items():
                _check_value(PERTURBABLE[name], value, f"{self.source}: parameters.{name}: sample {s} draws",
                             self.airframe)
        grid = list(itertools.product(*(p.grid_values() for p in self.grid)))
        jobs = []
        for flight in self.flight_names():
            for g, point in enumerate(grid):
                fixed = dict(zip((p.name for p in self.grid), point))
                for s, (seed, values) in enumerate(samples):
                    jobs.append(FlightJob(len(jobs), flight, g, s, seed,
                                          {p.name: {**fixed, **values}[p.name] for p in self.parameters}))
        return jobs

    def to_json(self) -> dict:
        return {"name": self.name, "airframe": self.airframe.name, "airframe_source": self.airframe_source,
                "flights": self.flight_names(), "flight_sources": list(self.flight_sources),
                "effects": sorted(self.effects), "samples": self.samples, "seed": self.seed,
                "batch": self.batch, "physics_rate_hz": self.physics_rate_hz,
                "grid_points": self.grid_points, "n_flights": self.n_flights,
                "parameters": {p.name: p.to_json() for p in self.parameters}}


def _builtin_flights() -> tuple[str, ...]:
    from autopilot.flights import BUILTIN_FLIGHTS
    return tuple(BUILTIN_FLIGHTS)


# ---- vehicles from a job ----------------------------------------------------------------------

def nominal_value(airframe: Airframe, name: str) -> float:
    """The value a parameter has in ``airframe`` (and the defaults of wind and digital effects)."""
    from autopilot.params import ParamStore
    from sim import DigitalEffects, Wind

    p = PERTURBABLE[name]
    if p.target == "plant":
        if name.startswith("I_") and name != "I_b_kg_m2":
            return airframe.physical.I_b_kg_m2["xyz".index(name[2])]
        return 1.0 if name == "I_b_kg_m2" else getattr(airframe.physical, p.field)
    if p.target == "aero":
        return getattr(airframe.aero, p.field)
    if p.target == "wind":
        if name == "gust_std_m_s":
            return 1.0
        return Wind().gust_tau_s if name == "gust_tau_s" else Wind().mean_ned_m_s[int(p.field)]
    if p.target == "digital":
        return getattr(DigitalEffects(), p.field)
    return ParamStore(airframe).get(p.field)


def vehicle_inputs(airframe: Airframe, values: dict[str, float]):
    """(params, plant, wind, digital) of a flight with these parameter values: the controller
    tuned for ``airframe`` with its perturbed gains and limits, the plant with its perturbed
    physical and aerodynamic values, the wind and the digital effects' magnitudes."""
    from autopilot.params import ParamStore
    from sim import DigitalEffects, Wind

    params = ParamStore(airframe)
    physical, aero, wind, digital = {}, {}, {}, {}
    inertia = list(airframe.physical.I_b_kg_m2)
    base_wind = Wind()
    mean, gust_std = list(base_wind.mean_ned_m_s), list(base_wind.gust_std_ned_m_s)
    for name, value in values.items():
        p = PERTURBABLE[name]
        if p.target == "controller":
            params.set(p.field, value)
        elif name == "I_b_kg_m2":
            inertia = [i * value for i in inertia]
        elif name.startswith("I_"):
            inertia["xyz".index(name[2])] = value
        elif p.target == "plant":
            physical[p.field] = value
        elif p.target == "aero":
            aero[p.field] = value
        elif name == "gust_std_m_s":
            gust_std = [s * value for s in gust_std]
        elif name == "gust_tau_s":
            wind["gust_tau_s"] = value
        elif p.target == "wind":
            mean[int(p.field)] = value
        else:
            digital[p.field] = int(value) if p.integer else value
    plant = replace(airframe, physical=replace(airframe.physical, I_b_kg_m2=tuple(inertia), **physical),
                    aero=replace(airframe.aero, **aero))
    return (params, plant, Wind(mean_ned_m_s=tuple(mean), gust_std_ned_m_s=tuple(gust_std), **wind),
            DigitalEffects(**digital))


# ---- parsing ----------------------------------------------------------------------------------

def load_spec(path: str | Path) -> CampaignSpec:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(f"{path}: no such campaign spec") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"{path}: cannot read: {exc}") from None
    return parse_spec(text, str(path), path.parent)


def parse_spec(text: str, source: str = "<spec>", base: Path = Path(".")) -> CampaignSpec:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: not valid TOML: {exc}") from None
    unknown = [k for k in doc if k not in SPEC_KEYS]
    if unknown:
        raise SpecError(f"{source}: unknown key {unknown[0]!r} (keys: {', '.join(SPEC_KEYS)})")
    name = doc.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise SpecError(f"{source}: name must be a non-empty string")
    airframe, airframe_source, airframe_text = _airframe(doc, source, base)
    flight_sources, flight_texts = _flights(doc, source, base)
    effects = _effects(doc, source)
    samples = _integer(doc, "samples", 1, source, minimum=1)
    seed = _integer(doc, "seed", 0, source, minimum=0)
    batch = _integer(doc, "batch", DEFAULT_BATCH, source, minimum=1)
    rate = doc.get("physics_rate_hz", 1000.0)
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (math.isfinite(rate) and rate > 0):
        raise SpecError(f"{source}: physics_rate_hz must be a positive number, got {rate!r}")
    n = airframe.control.Ts_s * rate
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise SpecError(f"{source}: physics_rate_hz = {rate:g} is not a whole multiple of the "
                        f"control rate {1 / airframe.control.Ts_s:g} Hz")
    table = doc.get("parameters", {})
    if not isinstance(table, dict):
        raise SpecError(f"{source}: [parameters] must be a table of parameter tables")
    parameters = tuple(_parameter(name, value, airframe, source) for name, value in table.items())
    _check_effects(parameters, effects, source)
    spec = CampaignSpec(name, source, airframe, airframe_source, tuple(flight_sources), effects, samples,
                        seed, batch, float(rate), parameters)
    fingerprint = json.dumps({**spec.to_json(), "batch": None, "airframe_text": airframe_text,
                              "flight_texts": flight_texts}, sort_keys=True)
    return replace(spec, fingerprint_text=fingerprint)


def _airframe(doc, source, base):
    spec = doc.get("airframe")
    if not isinstance(spec, str) or not spec:
        raise SpecError(f"{source}: airframe must name a built-in airframe or a file")
    from airframes import BUILTIN
    where = spec if spec.lower() in BUILTIN else str(base / spec)
    try:
        airframe = load_airframe(where)
    except AirframeError as exc:
        raise SpecError(f"{source}: airframe: {exc}") from None
    return airframe, where, Path(airframe.source).read_text(encoding="utf-8")


def _flights(doc, source, base):
    from autopilot.flights import FlightError, load_flight
    if "flight" in doc and "flights" in doc:
        raise SpecError(f"{source}: give flight or flights, not both")
    given = doc.get("flights", doc.get("flight", "paper"))
    given = [given] if isinstance(given, str) else given
    if not isinstance(given, list) or not given or not all(isinstance(f, str) and f for f in given):
        raise SpecError(f"{source}: flights must be a flight name or file, or a non-empty list of them")
    sources, texts = [], []
    for f in given:
        where = f if f in _builtin_flights() else str(base / f)
        try:
            load_flight(where)
        except FlightError as exc:
            raise SpecError(f"{source}: flights: {exc}") from None
        sources.append(where)
        texts.append(f if f in _builtin_flights() else Path(where).read_text(encoding="utf-8"))
    names = [Path(s).stem for s in sources]
    if len(set(names)) != len(names):
        raise SpecError(f"{source}: flights: two flights have the same name")
    return sources, texts


def _effects(doc, source):
    from sim import parse_effects
    given = doc.get("effects", "none")
    if not (isinstance(given, str) or (isinstance(given, list) and all(isinstance(e, str) for e in given))):
        raise SpecError(f"{source}: effects must be a string or a list of effect names")
    try:
        return parse_effects(given)
    except ValueError as exc:
        raise SpecError(f"{source}: effects: {exc}") from None


def _integer(doc, key, default, source, minimum):
    value = doc.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise SpecError(f"{source}: {key} must be an integer >= {minimum}, got {value!r}")
    return value


def _number(value, where) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _parameter(name, table, airframe, source) -> ParameterSpec:
    where = f"{source}: parameters.{name}"
    if name not in PERTURBABLE:
        raise SpecError(f"{where}: unknown parameter (perturbable: {', '.join(PERTURBABLE)})")
    if not isinstance(table, dict):
        raise SpecError(f"{where}: must be a table with one of {', '.join(DISTRIBUTIONS)}")
    extra = [k for k in table if k not in (*DISTRIBUTIONS, "relative")]
    if extra:
        raise SpecError(f"{where}: unknown key {extra[0]!r} (keys: uniform, normal, grid, relative)")
    given = [d for d in DISTRIBUTIONS if d in table]
    if len(given) != 1:
        raise SpecError(f"{where}: give exactly one of {', '.join(DISTRIBUTIONS)}")
    distribution = given[0]
    relative = table.get("relative", False)
    if not isinstance(relative, bool):
        raise SpecError(f"{where}: relative must be true or false")
    p = PERTURBABLE[name]
    if name in VECTOR_SCALED and not relative:
        raise SpecError(f"{where}: scales three values together: give relative = true")
    args = _distribution_args(distribution, table[distribution], f"{where}: {distribution}")
    if p.integer and (distribution != "grid" or relative or any(a != int(a) for a in args)):
        raise SpecError(f"{where}: takes integer values: give an absolute grid of integers")
    spec = ParameterSpec(name, distribution, args, relative, nominal_value(airframe, name))
    ends = spec.args if distribution != "normal" else ()
    for x in ends:                      # the map is monotonic: the ends of a range bound it
        _check_value(p, spec.value(x), f"{where}: {distribution} {x:g}{' (relative)' if relative else ''} gives",
                     airframe)
    return spec


def _distribution_args(distribution, value, where) -> tuple[float, ...]:
    if distribution == "grid":
        if isinstance(value, dict):
            keys = sorted(value)
            if keys != ["num", "start", "stop"]:
                raise SpecError(f"{where}: a grid table needs start, stop and num")
            num = value["num"]
            if isinstance(num, bool) or not isinstance(num, int) or num < 1:
                raise SpecError(f"{where}: num must be a positive integer, got {num!r}")
            start, stop = _number(value["start"], where), _number(value["stop"], where)
            return tuple(float(x) for x in np.linspace(start, stop, num))
        if not isinstance(value, list):
            raise SpecError(f"{where}: must be a list of values or {{start, stop, num}}")
        if not value:
            raise SpecError(f"{where}: empty grid")
        values = tuple(_number(v, where) for v in value)
        if len(set(values)) != len(values):
            raise SpecError(f"{where}: repeats a value")
        return values
    if not isinstance(value, list) or len(value) != 2:
        what = "[low, high]" if distribution == "uniform" else "[mean, std]"
        raise SpecError(f"{where}: must be {what}")
    a, b = (_number(v, where) for v in value)
    if distribution == "uniform" and not a < b:
        raise SpecError(f"{where}: empty range [{a:g}, {b:g}] (needs low < high)")
    if distribution == "normal" and not b > 0:
        raise SpecError(f"{where}: the standard deviation must be positive, got {b:g}")
    return a, b


def _check_value(p: Perturbable, value: float, where: str, airframe: Airframe) -> None:
    """A value the parameter can take, or SpecError naming it."""
    unit = f" {p.unit}" if p.unit else ""
    if p.positive and not value > 0:
        raise SpecError(f"{where} {p.name} = {value:g}{unit}: must be positive")
    if p.nonnegative and not value >= 0:
        raise SpecError(f"{where} {p.name} = {value:g}{unit}: must not be negative")
    if p.target == "controller":
        from autopilot.params import ParamStore
        from autopilot.params.schema import ParamError
        try:
            ParamStore(airframe).definition(p.field).check(value)
        except ParamError as exc:
            raise SpecError(f"{where} {p.name}: {exc}") from None
    if p.name == "quantization_bits" and not 2 <= value <= 52:
        raise SpecError(f"{where} {p.name} = {value:g}: must be in [2, 52]")
    if p.name == "jitter_max_fraction" and not value < 1:
        raise SpecError(f"{where} {p.name} = {value:g}: must be below 1")


def _check_effects(parameters, effects, source) -> None:
    aero = effects & {"flapping", "drag"}
    for p in parameters:
        target = PERTURBABLE[p.name].target
        if target == "wind" and ("wind" not in effects or not aero):
            raise SpecError(f"{source}: parameters.{p.name}: the wind acts only through the flapping "
                            "and drag effects: add wind and at least one of them to effects")
        if target == "aero" and not aero:
            raise SpecError(f"{source}: parameters.{p.name}: an aerodynamic coefficient needs the "
                            "flapping or drag effect in effects")

