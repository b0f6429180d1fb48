"""Generated malformed parameter sets: never a traceback, always one-line errors and exit code 2.

Each example starts from the paper's parameter file and applies one to three mutations (a
value of the wrong type, sign, range or unit; a missing, unknown or misplaced key; a section
replaced by garbage; a corrupted file).  Through :func:`params.load` a set either raises a
:class:`ParameterError` whose lines all name a key or the file, or loads into finite SI
values inside the schema's ranges.  Through the CLI (``simulate --params FILE``) an invalid
set must exit with code 2, print only ``error: ...`` lines and write nothing, before any
simulation (the simulation is replaced by a function that fails the test if reached).
"""

from __future__ import annotations

import contextlib
import datetime
import io
import json
import math
import tempfile
import tomllib
from pathlib import Path
from unittest import mock

from hypothesis import HealthCheck, assume, event, given, settings, strategies as st

from his_exudyn import params as P
from his_exudyn.cli import main
from his_exudyn.errors import ParameterError

SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

BASE = tomllib.loads(P.default().to_toml())
KEYS = [(s, k) for s, specs in P.SCHEMA.items() for k in specs]
REQUIRED = [(s, k) for s, k in KEYS if P.SCHEMA[s][k].default is None]


# ---------------------------------------------------------------- a small TOML writer
def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)   # JSON string escapes are valid TOML basic-string escapes
    if isinstance(v, (datetime.date, datetime.datetime)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data: dict) -> str:
    top = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    out = top + [""]
    for section, values in data.items():
        if isinstance(values, dict):
            out.append(f"[{json.dumps(section)}]")
            out += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in values.items()]
            out.append("")
    return "\n".join(out)


# ---------------------------------------------------------------- strategies
names = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12)
bad_numbers = st.sampled_from([0, 0.0, -0.0, -1, -1e-9, float("nan"), float("inf"), float("-inf"),
                               1e300, -1e300, 1e-300, 10 ** 30, 10 ** 400, 2 ** 63])
unit_strings = st.builds(lambda x, u: f"{x:g} {u}", st.floats(-1e3, 1e3, allow_nan=False),
                         st.sampled_from(["bar", "mm", "ml", "kg", "N/m", "s", "furlong", "MM", "Pa s",
                                          "", "deg", "kPa", "l/min", "g0", "m^2"]))
# bad numbers and unit strings repeated: one_of picks its branches about equally often
garbage = st.one_of(
    bad_numbers, bad_numbers, bad_numbers, unit_strings, unit_strings, st.text(max_size=20),
    st.booleans(),
    st.lists(st.integers(-5, 5), max_size=3), st.dictionaries(names, st.integers(), max_size=2),
    st.dates(), st.floats(), st.integers(-10 ** 6, 10 ** 6))


@st.composite
def mutated_sets(draw):
    """(parameter dict, list of mutation names): 1-3 mutations of the paper's set."""
    data = json.loads(json.dumps(BASE))   # deep copy of plain data
    done = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["value", "value", "value", "extreme", "delete", "unknown_key",
                                     "unknown_section", "section_garbage", "top_level", "misplaced"]))
        section, key = draw(st.sampled_from(KEYS))
        if kind == "value":
            data.setdefault(section, {})
            if isinstance(data[section], dict):
                data[section][key] = draw(garbage)
        elif kind == "extreme":   # values that overflow or poison float arithmetic
            if isinstance(data.get(section), dict):
                data[section][key] = draw(st.sampled_from(
                    [10 ** 400, -10 ** 400, float("nan"), float("inf"), "1e400 kg", "nan m", 2 ** 64]))
        elif kind == "delete":
            s, k = draw(st.sampled_from(REQUIRED))
            if isinstance(data.get(s), dict):
                data[s].pop(k, None)
        elif kind == "unknown_key":
            if isinstance(data.get(section), dict):
                data[section][draw(names) + "_x"] = draw(garbage)
        elif kind == "unknown_section":
            data[draw(names) + "_s"] = {"a": 1}
        elif kind == "section_garbage":
            data[section] = draw(st.one_of(st.integers(), st.text(max_size=5), st.lists(st.integers(), max_size=2)))
        elif kind == "top_level":
            data[key] = draw(garbage)
        elif kind == "misplaced":
            other = draw(st.sampled_from([s for s in P.SCHEMA if s != section]))
            if isinstance(data.get(other), dict):
                data[other][key] = 1.0
        done.append(kind)
    return data, done


@st.composite
def corrupted_files(draw):
    """Bytes of a parameter file corrupted at the text level (TOML syntax, encoding, size)."""
    text = to_toml(BASE).encode()
    kind = draw(st.sampled_from(["truncate", "insert", "bad_utf8", "duplicate_line", "drop_equals",
                                 "empty", "binary"]))
    lines = text.split(b"\n")
    i = draw(st.integers(0, len(lines) - 1))
    if kind == "truncate":
        text = text[:draw(st.integers(0, len(text) - 1))]
    elif kind == "insert":
        pos = draw(st.integers(0, len(text)))
        text = text[:pos] + draw(st.sampled_from([b"=", b"[", b"]", b'"', b"\x00", b"= =", b"[[x]]"])) + text[pos:]
    elif kind == "bad_utf8":
        pos = draw(st.integers(0, len(text)))
        text = text[:pos] + draw(st.sampled_from([b"\xff", b"\xc3", b"\xe4", b"\x80\x80"])) + text[pos:]
    elif kind == "duplicate_line":
        lines.insert(i, lines[i])
        text = b"\n".join(lines)
    elif kind == "drop_equals":
        lines[i] = lines[i].replace(b"=", b" ")
        text = b"\n".join(lines)
    elif kind == "empty":
        text = draw(st.sampled_from([b"", b"\n\n", b"# only a comment\n"]))
    else:
        text = draw(st.binary(min_size=1, max_size=64))
    return text


# ---------------------------------------------------------------- properties
def _check_loaded(p: P.Params):
    """A set that loads must be finite SI inside the schema ranges (no silent garbage)."""
    for section, specs in P.SCHEMA.items():
        for key, spec in specs.items():
            v = p[section][key]
            if spec.kind == "float":
                assert isinstance(v, float) and math.isfinite(v), (section, key, v)
                assert spec.lo is None or v >= spec.lo
                assert spec.hi is None or v <= spec.hi
            elif spec.kind == "int":
                assert isinstance(v, int) and not isinstance(v, bool)
            elif spec.kind == "choice":
                assert v in spec.choices
            else:
                assert isinstance(v, bool)


def _check_error_lines(exc: ParameterError, origin: str):
    lines = exc.lines
    assert lines, "an error must say something"
    for line in lines:
        assert line and "\n" not in line and "Traceback" not in line
        assert line.isprintable(), repr(line)
        assert len(line) < 400, line
        assert line.startswith(origin) or line.startswith("parameter file") or line.startswith("--set"), line


def _load_file(data_or_bytes, tmp: Path):
    f = tmp / "p.toml"
    if isinstance(data_or_bytes, bytes):
        f.write_bytes(data_or_bytes)
    else:
        f.write_text(to_toml(data_or_bytes), encoding="utf-8")
    return f


@settings(max_examples=300, **SETTINGS)
@given(mutated_sets())
def test_load_never_crashes_and_names_every_problem(case):
    data, kinds = case
    with tempfile.TemporaryDirectory() as tmp:
        f = _load_file(data, Path(tmp))
        try:
            p = P.load(f)
        except ParameterError as exc:
            event("rejected")
            _check_error_lines(exc, str(f))
        else:
            event("accepted")
            _check_loaded(p)


@settings(max_examples=150, **SETTINGS)
@given(corrupted_files())
def test_corrupted_files_are_one_line_errors(raw):
    with tempfile.TemporaryDirectory() as tmp:
        f = _load_file(raw, Path(tmp))
        try:
            p = P.load(f)
        except ParameterError as exc:
            _check_error_lines(exc, str(f))
        else:
            _check_loaded(p)   # e.g. a duplicated comment line is harmless


@settings(max_examples=200, **SETTINGS)
@given(st.lists(st.tuples(st.sampled_from(KEYS + [("vehicle", "mass"), ("vehicel", "sprung_mass")]),
                          st.one_of(st.text(max_size=15), unit_strings,
                                    bad_numbers.map(repr))), min_size=1, max_size=3))
def test_set_overrides_are_validated_like_the_file(items):
    overrides = [f"{s}.{k}={v}" for (s, k), v in items]
    try:
        p = P.load(overrides=overrides)
    except ParameterError as exc:
        for line in exc.lines:
            assert line.isprintable() and len(line) < 400, line
            assert (line.startswith("--set") or line.startswith(str(P.DEFAULT_FILE))
                    or line.startswith("parameter name")), line
    else:
        _check_loaded(p)


def _run_cli(argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _simulation_reached(*args, **kwargs):
    raise AssertionError("an invalid parameter set reached the simulation")


@settings(max_examples=250, **SETTINGS)
@given(st.one_of(mutated_sets(), corrupted_files()))
def test_cli_rejects_invalid_sets_before_simulating(case):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        f = _load_file(case if isinstance(case, bytes) else case[0], tmp)
        try:
            P.load(f)
            valid = True
        except ParameterError:
            valid = False
        assume(not valid)   # valid-but-odd sets would simulate: the load test covers them
        out = tmp / "out"
        with mock.patch("his_exudyn.simulate.simulate", _simulation_reached):
            code, stdout, stderr = _run_cli(["simulate", "--params", str(f), "--out", str(out),
                                             "--quiet", "--no-plot", "--t-end", "0.01"])
        assert code == 2
        assert stdout == ""
        lines = stderr.strip().splitlines()
        assert lines and all(line.startswith("error: ") for line in lines), stderr
        assert "Traceback" not in stderr
        assert not out.exists() or not any(out.iterdir())


FLOAT_KEYS = [(s, k) for s, k in KEYS
              if P.SCHEMA[s][k].kind == "float" and s not in ("simulation", "road")]


@st.composite
def odd_valid_sets(draw):
    """The paper's set with 1-3 values drawn log-uniformly over their whole plausible range."""
    data = json.loads(json.dumps(BASE))
    for _ in range(draw(st.integers(1, 3))):
        s, k = draw(st.sampled_from(FLOAT_KEYS))
        spec = P.SCHEMA[s][k]
        if spec.check == "unit":
            lo, hi = 1e-3, 0.9
        else:
            lo = max(spec.lo if spec.lo is not None else 1e-9, 1.0 if spec.check == "ge1" else 1e-9)
            hi = spec.hi
        data[s][k] = math.exp(draw(st.floats(math.log(lo), math.log(hi))))
    return data


@settings(max_examples=40, **SETTINGS)
@given(odd_valid_sets())
def test_valid_but_odd_sets_run_or_fail_cleanly(data):
    """Extreme but valid values: a short run either writes a finite, complete response or
    stops with one-line errors (diverged, road beyond the model, ...) -- never a traceback."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        f = _load_file(data, tmp)
        try:
            P.load(f)
        except ParameterError:
            assume(False)   # a cross-check refused the combination: covered above
        out = tmp / "out"
        code, stdout, stderr = _run_cli(["simulate", "--params", str(f), "--out", str(out), "--quiet",
                                         "--no-plot", "--t-end", "0.02", "--height", "0.005"])
        assert "Traceback" not in stderr
        if code == 0:
            event("ran")
            rows = (out / "response.csv").read_text().splitlines()
            values = [[float(c) for c in row.split(",")] for row in rows[1:]]
            assert len(values) == 21 and all(math.isfinite(v) for row in values for v in row)
        else:
            event("stopped")
            assert code == 2
            lines = stderr.strip().splitlines()
            assert lines and all(line.startswith("error: ") for line in lines), stderr
            assert not (out / "response.csv").exists()
