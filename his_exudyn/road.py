"""Road inputs: vertical road displacement r(t) [m] and its rate [m/s] under each tyre.

Every input is a callable object with ``value(t)`` and ``rate(t)`` (scalar floats, cheap,
because they are evaluated inside Exudyn user functions at every solver stage).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import DataError, ParameterError


class RoadInput:
    """Base class: r(t) = 0."""

    def value(self, t: float) -> float:
        return 0.0

    def rate(self, t: float) -> float:
        return 0.0

    @property
    def amplitude(self) -> float:
        """Largest |r| [m], used to reject inputs beyond the model's validity."""
        return 0.0

    @property
    def events(self) -> list[tuple[float, float]]:
        """Time intervals [s] in which the input changes quickly (solvers refine the step there)."""
        return []


@dataclass
class SmoothStep(RoadInput):
    """Step of ``height`` [m] starting at ``t0`` [s] with a smooth rise over ``rise_time`` [s].

    shape "half-cosine": r = h (1 - cos(pi s))/2, s = (t - t0)/rise_time (C1, default);
    "linear": a ramp (C0).  A true step would give an infinite tyre-damper force.
    """

    height: float
    t0: float = 0.0
    rise_time: float = 0.005
    shape: str = "half-cosine"

    def __post_init__(self):
        if not (self.rise_time > 0 and math.isfinite(self.rise_time)):
            raise ParameterError(f"road rise_time = {self.rise_time!r} s must be positive")
        if self.shape not in ("half-cosine", "linear"):
            raise ParameterError(f"road step shape = {self.shape!r} must be 'half-cosine' or 'linear'")

    def value(self, t):
        s = (t - self.t0) / self.rise_time
        if s <= 0.0:
            return 0.0
        if s >= 1.0:
            return self.height
        if self.shape == "linear":
            return self.height * s
        return 0.5 * self.height * (1.0 - math.cos(math.pi * s))

    def rate(self, t):
        s = (t - self.t0) / self.rise_time
        if s <= 0.0 or s >= 1.0:
            return 0.0
        if self.shape == "linear":
            return self.height / self.rise_time
        return 0.5 * self.height * math.pi / self.rise_time * math.sin(math.pi * s)

    @property
    def amplitude(self):
        return abs(self.height)

    @property
    def events(self):
        return [(self.t0, self.t0 + self.rise_time)]


@dataclass
class HalfSineBump(RoadInput):
    """Half-sine bump of ``height`` [m] lasting ``duration`` [s] from ``t0`` [s]
    (a bump of length L passed at speed v has duration L/v)."""

    height: float
    duration: float
    t0: float = 0.0

    def __post_init__(self):
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise ParameterError(f"bump duration = {self.duration!r} s must be positive")

    def value(self, t):
        s = (t - self.t0) / self.duration
        return self.height * math.sin(math.pi * s) if 0.0 < s < 1.0 else 0.0

    def rate(self, t):
        s = (t - self.t0) / self.duration
        return self.height * math.pi / self.duration * math.cos(math.pi * s) if 0.0 < s < 1.0 else 0.0

    @property
    def amplitude(self):
        return abs(self.height)

    @property
    def events(self):
        return [(self.t0, self.t0 + self.duration)]


@dataclass
class Ramp(RoadInput):
    """Linear ramp from 0 to ``height`` [m] between ``t0`` and ``t0 + duration`` [s], then level."""

    height: float
    duration: float
    t0: float = 0.0

    def __post_init__(self):
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise ParameterError(f"ramp duration = {self.duration!r} s must be positive")

    def value(self, t):
        s = (t - self.t0) / self.duration
        return self.height * min(max(s, 0.0), 1.0)

    def rate(self, t):
        s = (t - self.t0) / self.duration
        return self.height / self.duration if 0.0 < s < 1.0 else 0.0

    @property
    def amplitude(self):
        return abs(self.height)

    @property
    def events(self):
        # only the two kinks excite the fast fluid modes
        return [(self.t0, self.t0), (self.t0 + self.duration, self.t0 + self.duration)]


class TabulatedProfile(RoadInput):
    """A tabulated profile r(t_i) = r_i [m], interpolated by a C1 monotone cubic (PCHIP);
    zero before the first sample and held after the last."""

    def __init__(self, t, r, name: str = "table"):
        t, r = np.asarray(t, float), np.asarray(r, float)
        if t.ndim != 1 or t.shape != r.shape or len(t) < 2:
            raise DataError(f"road profile {name}: needs at least two (t, r) samples of equal length")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(r))):
            raise DataError(f"road profile {name}: contains NaN or infinite values")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0)) + 1
            raise DataError(f"road profile {name}: time is not increasing at sample {k + 1}")
        self.t, self.r, self.name = t, r, name
        from scipy.interpolate import PchipInterpolator  # lazy: scipy costs start-up time
        self._f = PchipInterpolator(t, r)
        self._df = self._f.derivative()

    def value(self, t):
        if t <= self.t[0]:
            return float(self.r[0]) if self.t[0] <= 0 else 0.0
        if t >= self.t[-1]:
            return float(self.r[-1])
        return float(self._f(t))

    def rate(self, t):
        if t <= self.t[0] or t >= self.t[-1]:
            return 0.0
        return float(self._df(t))

    @property
    def amplitude(self):
        return float(np.max(np.abs(self.r)))

    @property
    def events(self):
        return [(float(self.t[0]), float(self.t[-1]))]


def read_profile_csv(path: str | Path, wheels: tuple[str, ...] = ("left", "right")) -> dict[str, RoadInput]:
    """Read ``t,left,right`` (s, m, m) from a CSV with a header; one profile per wheel column."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise DataError(f"road profile {path} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"road profile {path} cannot be read: {exc}") from None
    if not lines:
        raise DataError(f"road profile {path}: file is empty")
    header = [h.strip() for h in lines[0].split(",")]
    if header[0] != "t":
        raise DataError(f"road profile {path}: first column must be 't' (s), found '{header[0]}'")
    missing = [w for w in wheels if w not in header]
    if missing:
        raise DataError(f"road profile {path}: missing column(s) {', '.join(missing)} (header: {','.join(header)})")
    rows = []
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(header):
            raise DataError(f"road profile {path}: line {lineno} has {len(cells)} values, header has {len(header)}")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise DataError(f"road profile {path}: line {lineno} has a value that is not a number") from None
    data = np.array(rows)
    if len(data) < 2:
        raise DataError(f"road profile {path}: needs at least two rows of data")
    return {w: TabulatedProfile(data[:, 0], data[:, header.index(w)], f"{path}:{w}") for w in wheels}


def case_inputs(case: str, height: float, rise_time: float = 0.005, t0: float = 0.0) -> dict[str, RoadInput]:
    """The paper's two cases: "bounce" (+h under both tyres) and "roll" (+h left, -h right)."""
    if case == "bounce":
        return {"left": SmoothStep(height, t0, rise_time), "right": SmoothStep(height, t0, rise_time)}
    if case == "roll":
        return {"left": SmoothStep(height, t0, rise_time), "right": SmoothStep(-height, t0, rise_time)}
    if case == "none":
        return {"left": RoadInput(), "right": RoadInput()}
    raise ParameterError(f"case = {case!r} must be 'bounce', 'roll' or 'none'")
