"""Parameter sets: TOML files in SI units, ``--set section.key=value`` overrides, validation.

A parameter set is a two-level table ``section.key``.  The schema below lists every key the
vehicle templates read, its dimension (for unit strings such as ``"7.07 mm"``), its range and
its default.  Loading checks everything at once and raises one :class:`ParameterError` whose
message has one line per problem, each naming the key, the value and the unit.
"""

from __future__ import annotations

import copy
import difflib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from .errors import ParameterError
from .units import UnitError, to_si


@dataclass(frozen=True)
class Spec:
    """One parameter: ``kind`` float|int|choice|bool, SI ``dim``, range, default (None = required)."""

    kind: str
    dim: str = "1"
    default: Any = None
    check: str = "positive"  # positive | nonneg | any | unit (0..1) | ge1
    choices: tuple = ()
    doc: str = ""


def _f(dim, default=None, check="positive", doc=""):
    return Spec("float", dim, default, check, doc=doc)


# The defaults reproduce the paper (Table 2) plus the documented assumptions of NOTES section 3;
# models/zhang2007_halfcar.toml states the source of each value.
SCHEMA: dict[str, dict[str, Spec]] = {
    "vehicle": {
        "sprung_mass": _f("kg", doc="sprung (body) mass M"),
        "roll_inertia": _f("kg m^2", doc="sprung-mass moment of inertia about the roll axis"),
        "unsprung_mass": _f("kg", doc="mass of each wheel station m"),
        "half_track": _f("m", doc="lateral distance of wheels and springs from the centre"),
        "spring_stiffness": _f("N/m", doc="suspension spring stiffness k_s (each side)"),
        "tyre_stiffness": _f("N/m", doc="tyre stiffness k_t"),
        "tyre_damping": _f("N s/m", 0.0, "nonneg", doc="tyre damping c_t"),
        "gravity": _f("m/s^2", 9.81, "nonneg", doc="gravitational acceleration"),
    },
    "fluid": {
        "bulk_modulus": _f("Pa", doc="oil bulk modulus beta at the mean pressure"),
        "bulk_modulus_slope": _f("1", 0.0, "nonneg",
                                 doc="d beta / d p (0: constant bulk modulus)"),
        "density": _f("kg/m^3", doc="oil density rho"),
        "viscosity": _f("Pa s", doc="dynamic viscosity mu"),
        "mean_pressure": _f("Pa", doc="mean (static) system pressure, absolute"),
        "ambient_pressure": _f("Pa", 0.0, "nonneg",
                               doc="pressure outside the cylinder acting on the rod area"),
        "vapour_pressure": _f("Pa", 0.0, "nonneg",
                              doc="cavitation limit: a chamber below it is reported"),
    },
    "cylinder": {
        "area_upper": _f("m^2", doc="full-bore (upper) piston area A_U"),
        "area_lower": _f("m^2", doc="annulus (lower, rod side) piston area A_L"),
        "dead_length": _f("m", doc="chamber volume at equilibrium / piston area"),
        "mount_half_track": _f("m", 0.0, "nonneg",
                               doc="lateral position of the struts (0: same as vehicle.half_track)"),
        "volume_coupling": Spec("bool", default=False,
                                doc="chamber compliance follows the stroke (nonlinear)"),
        "travel_limit": _f("m", 0.09, doc="strut travel from equilibrium beyond which a run stops"),
    },
    "accumulator": {
        "precharge_pressure": _f("Pa", doc="gas precharge pressure p_0 (absolute)"),
        "precharge_volume": _f("m^3", doc="gas volume at precharge V_0"),
        "gas_index": Spec("float", "1", None, "ge1", doc="polytropic index n of the dynamics"),
        "charge": Spec("choice", default="isothermal", choices=("isothermal", "adiabatic"),
                       doc="rule giving the gas volume at the mean pressure from the precharge"),
        "law": Spec("choice", default="polytropic", choices=("polytropic", "linear"),
                    doc="gas law: polytropic p V^n = const, or linear (compliance frozen at p_m)"),
        "min_gas_fraction": Spec("float", "1", 0.05, "unit",
                                 doc="gas volume / precharge volume below which a run stops"),
    },
    "valves": {
        "cylinder_resistance": _f("Pa s/m^3", doc="linear loss R of each cylinder damper valve"),
        "accumulator_resistance": _f("Pa s/m^3", doc="linear loss R of each accumulator valve"),
        "cylinder_quadratic": _f("Pa s^2/m^6", 0.0, "nonneg",
                                 doc="quadratic orifice coefficient K (dp = R Q + K Q|Q|)"),
        "accumulator_quadratic": _f("Pa s^2/m^6", 0.0, "nonneg",
                                    doc="quadratic orifice coefficient of accumulator valves"),
    },
    "pipes": {
        "diameter": _f("m", doc="internal pipe diameter"),
        "length_short": _f("m", doc="pipe from the annulus-side valve to the junction"),
        "length_long": _f("m", doc="pipe from the junction to the full-bore-side valve"),
        "elements_per_pipe": Spec("int", "1", 1, "ge1", doc="lumped elements per pipe"),
    },
    "layout": {
        "accumulator_side": Spec("choice", default="annulus",
                                 choices=("annulus", "left", "right"),
                                 doc="where the short pipe (and so the accumulator) sits: at each "
                                     "circuit's annulus chamber (mirror images) or at one side"),
    },
    "road": {
        "rise_time": _f("s", 0.005, doc="rise time of a smoothed step"),
        "max_height": _f("m", 0.15, doc="largest road input accepted before a run"),
    },
    "simulation": {
        "step_size": _f("s", 1e-3, doc="time step of the implicit solver"),
        "fine_step": _f("s", 1e-4, doc="time step while the road input changes and just after"),
        "fine_window": _f("s", 0.05, "nonneg",
                          doc="time after each road event still integrated with fine_step"),
        "output_step": _f("s", 1e-3, doc="sampling interval of the recorded response"),
        "t_end": _f("s", 2.0, doc="default simulated time"),
        "pressure_limit": _f("Pa", 2e8, doc="sanity bound: a pressure beyond it stops the run"),
    },
}


def _is_finite_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class Params:
    """A validated parameter set (SI).  Read with ``p["fluid"]["density"]`` or ``p.get("fluid.density")``."""

    def __init__(self, data: Mapping[str, Mapping[str, Any]], source: str = "<dict>"):
        self._data = validate(data, source)
        self.source = source

    def __getitem__(self, section: str) -> dict[str, Any]:
        return self._data[section]

    def get(self, dotted: str):
        section, key = _split_key(dotted)
        return self._data[section][key]

    def as_dict(self) -> dict[str, dict[str, Any]]:
        return copy.deepcopy(self._data)

    def replace(self, overrides: Mapping[str, Any]) -> "Params":
        """A new set with ``{"section.key": value}`` applied and validated."""
        data = self.as_dict()
        for dotted, value in overrides.items():
            section, key = _split_key(dotted)
            data.setdefault(section, {})[key] = value
        return Params(data, self.source)

    def scalar_keys(self) -> list[str]:
        """Dotted names of every continuous (float) parameter, e.g. for sensitivities."""
        return [f"{s}.{k}" for s, specs in SCHEMA.items() for k, spec in specs.items()
                if spec.kind == "float" and s in self._data]

    def to_toml(self) -> str:
        lines = []
        for section, values in self._data.items():
            lines.append(f"[{section}]")
            for key, value in values.items():
                if isinstance(value, bool):
                    text = "true" if value else "false"
                elif isinstance(value, str):
                    text = f'"{value}"'
                else:
                    text = repr(value)
                lines.append(f"{key} = {text}")
            lines.append("")
        return "\n".join(lines)

    def __repr__(self):
        return f"Params({self.source!r})"


def _split_key(dotted: str) -> tuple[str, str]:
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise ParameterError(f"parameter name '{dotted}' must have the form section.key")
    return parts[0], parts[1]


def _suggest(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def validate(data: Mapping[str, Mapping[str, Any]], source: str = "<dict>") -> dict:
    """Check ``data`` against :data:`SCHEMA`; return a new dict in SI with defaults filled in."""
    problems: list[str] = []
    out: dict[str, dict[str, Any]] = {}
    if not isinstance(data, Mapping):
        raise ParameterError(f"{source}: parameters must be a table of sections")
    for section in data:
        if section not in SCHEMA:
            problems.append(f"unknown section [{section}]{_suggest(section, SCHEMA)}")
        elif not isinstance(data[section], Mapping):
            problems.append(f"[{section}] must be a table of key = value")
    for section, specs in SCHEMA.items():
        given = data.get(section, {}) if isinstance(data.get(section, {}), Mapping) else {}
        for key in given:
            if key not in specs:
                problems.append(f"unknown parameter {section}.{key}{_suggest(key, specs)}")
        values: dict[str, Any] = {}
        for key, spec in specs.items():
            name = f"{section}.{key}"
            if key not in given:
                if spec.default is None:
                    problems.append(f"missing parameter {name} [{spec.dim}]: {spec.doc}")
                    continue
                values[key] = spec.default
                continue
            value, problem = _check_value(name, given[key], spec)
            if problem:
                problems.append(problem)
            else:
                values[key] = value
        out[section] = values
    if not problems:
        problems.extend(_cross_checks(out))
    if problems:
        raise ParameterError("\n".join(f"{source}: {p}" for p in problems))
    return out


def _check_value(name: str, raw, spec: Spec):
    if spec.kind == "bool":
        if isinstance(raw, bool):
            return raw, None
        return None, f"{name} = {raw!r}: expected true or false"
    if spec.kind == "choice":
        if isinstance(raw, str) and raw in spec.choices:
            return raw, None
        return None, (f"{name} = {raw!r}: expected one of "
                      + ", ".join(f"'{c}'" for c in spec.choices)
                      + (_suggest(raw, spec.choices) if isinstance(raw, str) else ""))
    if spec.kind == "int":
        if isinstance(raw, bool) or not isinstance(raw, int):
            if isinstance(raw, float) and raw.is_integer():
                raw = int(raw)
            else:
                return None, f"{name} = {raw!r}: expected a whole number"
        if spec.check == "ge1" and raw < 1:
            return None, f"{name} = {raw}: must be at least 1"
        if raw > 1000:
            return None, f"{name} = {raw}: must be at most 1000"
        return int(raw), None
    try:
        value = to_si(raw, spec.dim)
    except UnitError as exc:
        return None, f"{name} = {raw!r}: {exc}"
    unit = f" {spec.dim}" if spec.dim != "1" else ""
    if not math.isfinite(value):
        return None, f"{name} = {raw!r}: must be a finite number{unit}"
    if spec.check == "positive" and not value > 0:
        return None, f"{name} = {raw!r}{unit}: must be positive"
    if spec.check == "nonneg" and value < 0:
        return None, f"{name} = {raw!r}{unit}: must not be negative"
    if spec.check == "ge1" and value < 1:
        return None, f"{name} = {raw!r}: must be at least 1"
    if spec.check == "unit" and not 0 <= value < 1:
        return None, f"{name} = {raw!r}: must be in [0, 1)"
    return value, None


def _cross_checks(p: dict) -> list[str]:
    problems = []
    acc, fluid, cyl = p["accumulator"], p["fluid"], p["cylinder"]
    if acc["precharge_pressure"] >= fluid["mean_pressure"]:
        problems.append(
            f"accumulator.precharge_pressure = {acc['precharge_pressure']:g} Pa is not below "
            f"fluid.mean_pressure = {fluid['mean_pressure']:g} Pa: the accumulator would hold "
            "no oil at the mean pressure")
    if cyl["area_upper"] <= cyl["area_lower"]:
        problems.append(
            f"cylinder.area_upper = {cyl['area_upper']:g} m^2 must be larger than "
            f"cylinder.area_lower = {cyl['area_lower']:g} m^2 (full bore vs annulus)")
    if fluid["ambient_pressure"] >= fluid["mean_pressure"]:
        problems.append(
            f"fluid.ambient_pressure = {fluid['ambient_pressure']:g} Pa must be below "
            f"fluid.mean_pressure = {fluid['mean_pressure']:g} Pa")
    if fluid["vapour_pressure"] >= fluid["mean_pressure"]:
        problems.append(
            f"fluid.vapour_pressure = {fluid['vapour_pressure']:g} Pa must be below "
            f"fluid.mean_pressure = {fluid['mean_pressure']:g} Pa")
    if cyl["travel_limit"] >= cyl["dead_length"]:
        problems.append(
            f"cylinder.travel_limit = {cyl['travel_limit']:g} m must be below "
            f"cylinder.dead_length = {cyl['dead_length']:g} m (a chamber would vanish)")
    sim = p["simulation"]
    if sim["output_step"] < sim["step_size"] * (1 - 1e-9):
        problems.append(
            f"simulation.output_step = {sim['output_step']:g} s is smaller than "
            f"simulation.step_size = {sim['step_size']:g} s")
    if sim["fine_step"] > sim["step_size"] * (1 + 1e-9):
        problems.append(
            f"simulation.fine_step = {sim['fine_step']:g} s is larger than "
            f"simulation.step_size = {sim['step_size']:g} s")
    return problems


def parse_override(text: str) -> tuple[str, Any]:
    """``"fluid.density=900"`` -> ``("fluid.density", 900)``; the value is read as TOML.

    A bare word that is not valid TOML (``charge=adiabatic``) is taken as a string.
    """
    if "=" not in text:
        raise ParameterError(f"--set {text!r}: expected section.key=value")
    key, raw = (s.strip() for s in text.split("=", 1))
    _split_key(key)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


DEFAULT_FILE = Path(__file__).resolve().parent / "data" / "zhang2007_halfcar.toml"


def read_toml(path: str | Path) -> dict:
    """Read a TOML file; a missing file or syntax error is one line with the line number."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParameterError(f"parameter file {path} not found") from None
    except IsADirectoryError:
        raise ParameterError(f"parameter file {path} is a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"parameter file {path} cannot be read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: TOML syntax error: {exc}") from None


def load(path: str | Path | None = None, overrides: Iterable[str] | Mapping[str, Any] = ()) -> Params:
    """Load a parameter file (default: the paper's half-car) and apply overrides.

    ``overrides`` is a list of ``"section.key=value"`` strings or a ``{"section.key": value}``
    mapping; both are validated exactly like the file.
    """
    path = Path(path) if path is not None else DEFAULT_FILE
    data = read_toml(path)
    if isinstance(overrides, Mapping):
        items = list(overrides.items())
    else:
        items = [parse_override(s) for s in overrides]
    for dotted, value in items:
        section, key = _split_key(dotted)
        if section in data and not isinstance(data[section], dict):
            continue  # reported by validate
        data.setdefault(section, {})[key] = value
    return Params(data, str(path))


def default() -> Params:
    """The paper's half-car parameters (models/zhang2007_halfcar.toml)."""
    return load()
