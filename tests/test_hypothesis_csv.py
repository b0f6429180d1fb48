"""Generated malformed CSV records: never a traceback, always a one-line error naming the file.

A valid record (uniform time, finite channels) is generated and then damaged: NaN or infinite
cells, empty or non-numeric cells, a time step out of line or backwards, a missing or extra
cell, a broken header, bytes that are not UTF-8, blank lines, an empty file.  Harmless
variations (CRLF line ends, a byte-order mark, comment lines, trailing blank lines) must still
load.  Checked through the identification reader (``Record.from_csv``), the CLI
``identify --csv FILE --json`` and the road-profile reader (``road.read_profile_csv``).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings, strategies as st

from his_exudyn.cli import main
from his_exudyn.errors import DataError
from his_exudyn.identification.record import Record
from his_exudyn.road import read_profile_csv

SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])
HARMFUL = ["nan_cell", "empty_cell", "text_cell", "time_jitter", "time_back", "drop_cell",
           "extra_cell", "header_no_t", "header_dup", "header_numbers", "bad_utf8", "blank_middle",
           "only_header", "empty"]
HARMLESS = ["crlf", "bom", "comment", "trailing_blank", "spaces"]
#: damages each reader must refuse (a road profile may be non-uniform and skips blank lines)
RECORD_REFUSES = set(HARMFUL)
ROAD_REFUSES = set(HARMFUL) - {"time_jitter", "blank_middle"}
HAS_IDENTIFY = importlib.util.find_spec("his_exudyn.commands.identify") is not None


@st.composite
def csv_records(draw, header=None):
    """(bytes, expected (t, data) or None if damaged, the damages done)."""
    n = draw(st.integers(2, 40))
    dt = draw(st.sampled_from([1e-3, 2e-3, 0.01, 0.1]))
    names = header or draw(st.lists(st.sampled_from(["y_wl", "y_wr", "y_v", "theta", "a", "b", "p"]),
                                    min_size=1, max_size=4, unique=True))
    units = [draw(st.sampled_from(["", " [m]"] if header else ["", " [m]", " [rad]"])) for _ in names]
    t = np.arange(n) * dt
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 16)))
    data = rng.normal(size=(n, len(names))) * np.exp(-t)[:, None]
    if header:   # a road profile starts on the level road the run starts from
        data = 0.01 * data
        data[0] = 0.0
    head = ",".join(["t"] + [nm + u for nm, u in zip(names, units)])
    rows = [[repr(float(v)) for v in np.r_[tk, row]] for tk, row in zip(t, data)]
    damage = draw(st.lists(st.sampled_from(HARMFUL + HARMLESS), max_size=2))
    k = draw(st.integers(0, n - 1))
    j = draw(st.integers(0, len(names)))
    eol, prefix, extra_lines = "\n", "", []
    applied = []
    for d in damage:
        has_cell = k < len(rows) and j < len(rows[k])
        if d in ("nan_cell", "empty_cell", "text_cell", "drop_cell", "extra_cell") and not has_cell:
            continue   # an earlier damage removed the cell
        applied.append(d)
        if d == "nan_cell":
            rows[k][j] = draw(st.sampled_from(["nan", "NaN", "inf", "-inf", "1e999", "-Infinity"]))
        elif d == "empty_cell":
            rows[k][j] = draw(st.sampled_from(["", " "]))
        elif d == "text_cell":
            rows[k][j] = draw(st.sampled_from(["x", "1,5", "1_000", "0x10", "--1", "1e", "true", "\"3\""]))
        elif d == "time_jitter":
            # skip when the time cell is gone or was already damaged: jitter would repair it
            cell_damaged = j == 0 and max(k, 1) == k and any(
                a in ("nan_cell", "empty_cell", "text_cell") for a in applied[:-1])
            if not (len(rows) > 2 and rows[max(k, 1)]) or cell_damaged:
                applied.pop()
                continue
            rows[max(k, 1)][0] = repr(float(t[max(k, 1)] + dt * draw(st.sampled_from([0.3, -0.3, 1e-3]))))
        elif d == "time_back":
            kk = max(k, 1)
            if not (len(rows) > kk and rows[kk] and rows[kk - 1]):
                applied.pop()
                continue
            rows[kk][0] = rows[kk - 1][0]
        elif d == "drop_cell":
            rows[k] = rows[k][:-1]
        elif d == "extra_cell":
            rows[k] = rows[k] + ["0.0"]
        elif d == "header_no_t":
            head = "time" + head[1:]
        elif d == "header_dup":
            head = head + "," + names[0]
            rows = [r + ["0.0"] for r in rows]
        elif d == "header_numbers":
            head = ",".join(["0.0"] * (len(names) + 1))
        elif d == "blank_middle":
            if len(rows) < 2:
                applied.pop()
                continue
            rows.insert(max(k, 1), [])
        elif d == "only_header":
            rows = []
        elif d == "crlf":
            eol = "\r\n"
        elif d == "bom":
            prefix = "\ufeff"
        elif d == "comment":
            extra_lines.append("# written by a test")
        elif d == "trailing_blank":
            rows.append([])
            rows.append([])
        elif d == "spaces":
            rows = [[f" {c} " for c in r] if r else r for r in rows]
    text = prefix + eol.join(extra_lines + [head] + [",".join(r) for r in rows]) + eol
    raw = text.encode("utf-8")
    if "bad_utf8" in damage:
        pos = draw(st.integers(0, len(raw)))
        raw = raw[:pos] + b"\xff\xfe" + raw[pos:]
    if "empty" in damage:
        raw = draw(st.sampled_from([b"", b"\n", b"   \n\n"]))
    harmful = [d for d in applied if d in HARMFUL]
    return raw, (None if harmful else (t, data)), harmful


def _write(raw: bytes, tmp: str) -> Path:
    f = Path(tmp) / "record.csv"
    f.write_bytes(raw)
    return f


def _check_one_line(exc: DataError, path: Path, kind: str = ""):
    msg = str(exc)
    assert "\n" not in msg and msg.isprintable(), repr(msg)
    assert str(path) in msg, msg
    assert len(msg) < 300, msg


@settings(max_examples=300, **SETTINGS)
@given(csv_records())
def test_record_reader_names_file_and_line(case):
    raw, expected, damage = case
    with tempfile.TemporaryDirectory() as tmp:
        f = _write(raw, tmp)
        try:
            rec = Record.from_csv(f)
        except DataError as exc:
            event("rejected")
            _check_one_line(exc, f)
            assert expected is None, f"a harmless file was rejected ({damage}): {exc}"
            return
        event("accepted")
        assert not RECORD_REFUSES & set(damage), f"damaged file accepted: {damage}"
        assert np.all(np.isfinite(rec.t)) and np.all(np.isfinite(rec.data))
        assert np.all(np.diff(rec.t) > 0)
        if expected is not None:   # the numbers come back exactly as written
            t, data = expected
            assert np.array_equal(rec.t, t) and np.array_equal(rec.data, data)


def _cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.skipif(not HAS_IDENTIFY, reason="the identify command is not in this tree yet")
@settings(max_examples=120, **SETTINGS)
@given(csv_records())
def test_identify_cli_fails_cleanly_or_prints_json(case):
    raw, expected, damage = case
    with tempfile.TemporaryDirectory() as tmp:
        f = _write(raw, tmp)
        try:
            Record.from_csv(f)
            readable = True
        except DataError:
            readable = False
        code, stdout, stderr = _cli(["identify", "--csv", str(f), "--json"])
        assert "Traceback" not in stderr
        if code == 0:
            assert readable, f"exit 0 on a file the reader rejects ({damage})"
            out = json.loads(stdout)
            assert "modes" in out
            event("identified")
        else:
            assert code == 2
            assert stdout == ""
            lines = stderr.strip().splitlines()
            assert lines and all(line.startswith(("error: ", "note: ")) for line in lines), stderr
            assert any(line.startswith("error: ") for line in lines)
            event("unreadable" if not readable else "identification refused")


@settings(max_examples=250, **SETTINGS)
@given(csv_records(header=["left", "right"]))
def test_road_profile_reader_names_file_and_line(case):
    raw, expected, damage = case
    with tempfile.TemporaryDirectory() as tmp:
        f = _write(raw, tmp)
        try:
            road = read_profile_csv(f)
        except DataError as exc:
            _check_one_line(exc, f)
            if expected is not None:
                # a harmless file is refused only because a profile must start at 0 m
                assert "must start at 0 m" in str(exc), str(exc)
            return
        assert not ROAD_REFUSES & set(damage), f"damaged profile accepted: {damage}"
        assert set(road) == {"left", "right"}
        if expected is not None:
            t, data = expected
            for i, w in enumerate(("left", "right")):
                assert np.array_equal(road[w].t, t) and np.array_equal(road[w].r, data[:, i])
        for w in road.values():
            assert math.isfinite(w.amplitude)
