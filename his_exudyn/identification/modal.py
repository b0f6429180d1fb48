"""Value objects of an identification: modes, real poles, rejected poles, the result.

Conventions: a continuous pole ``lambda`` [1/s]; ``zeta = -Re(lambda)/|lambda|``;
``f_n_hz = |lambda|/(2 pi)`` (undamped natural frequency) and ``f_d_hz = |Im(lambda)|/(2 pi)``
(damped frequency) are both reported because the paper's Table 1 mixes them.  Of each complex
pair only the pole with ``Im > 0`` is listed.  Shapes are dicts ``channel -> complex`` in the
channels' own units; by default each is divided by its largest coefficient.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

from ..errors import HisError
from ..poles import PoleProperties

HEAVY_DAMPING = 0.8  # flag only: heavily damped modes are physical here (hop 2, zeta ~0.93)
WEAK_CONTRIBUTION = 0.01  # flag modes whose share of the response RMS is below 1 %


def normalise_shape(shape: Mapping[str, complex], reference_channel: str) -> dict[str, complex]:
    """Divide a complex shape by its ``reference_channel`` coefficient (which becomes 1 at 0 deg)."""
    if reference_channel not in shape:
        raise HisError(f"reference channel '{reference_channel}' is not in the shape "
                       f"(channels: {', '.join(shape)})")
    ref = complex(shape[reference_channel])
    biggest = max(abs(complex(v)) for v in shape.values())
    if abs(ref) == 0 or abs(ref) <= 1e-12 * biggest:
        raise HisError(f"reference channel '{reference_channel}' has a zero coefficient in "
                       "this shape")
    return {k: complex(v) / ref for k, v in shape.items()}


def normalise_to_largest(shape: Mapping[str, complex]) -> dict[str, complex]:
    """Divide a shape by its coefficient of largest magnitude (first one on ties)."""
    ref = max(shape, key=lambda k: abs(complex(shape[k])))
    return normalise_shape(shape, ref) if abs(complex(shape[ref])) > 0 else dict(shape)


def polar_deg(z: complex) -> tuple[float, float]:
    """(magnitude, phase in degrees in (-180, 180])."""
    mag, ph = abs(z), math.degrees(cmath.phase(z))
    if ph <= -180.0:
        ph += 360.0
    return float(mag), float(ph)


@dataclass(frozen=True)
class IdentifiedMode(PoleProperties):
    """An oscillatory mode: pole ``eigenvalue`` [1/s] (Im > 0) and complex ``shape``."""

    eigenvalue: complex
    shape: Mapping[str, complex]
    name: str | None = None
    flags: tuple[str, ...] = ()
    contribution: float | None = None  # share of the fitted response RMS (0..1)

    def shape_vector(self, channels: Sequence[str]):
        """The shape as a complex numpy vector in ``channels`` order."""
        import numpy as np

        return np.array([complex(self.shape[c]) for c in channels])

    def normalised(self, reference_channel: str) -> "IdentifiedMode":
        """A copy whose shape is 1 at 0 deg in ``reference_channel``."""
        return replace(self, shape=normalise_shape(self.shape, reference_channel))

    def to_json_dict(self) -> dict:
        d = {
            "eigenvalue": [float(self.eigenvalue.real), float(self.eigenvalue.imag)],
            "zeta": float(self.zeta),
            "f_n_hz": float(self.f_n_hz),
            "f_d_hz": float(self.f_d_hz),
            "shape": {k: list(polar_deg(complex(v))) for k, v in self.shape.items()},
            "name": self.name,
            "flags": list(self.flags),
        }
        if self.contribution is not None:
            d["contribution"] = float(self.contribution)
        return d


@dataclass(frozen=True)
class RealPole:
    """A non-oscillatory pole ``eigenvalue`` < 0 [1/s] with its time constant -1/lambda [s]."""

    eigenvalue: float
    shape: Mapping[str, float] = field(default_factory=dict)
    flags: tuple[str, ...] = ()
    contribution: float | None = None

    @property
    def time_constant_s(self) -> float:
        return -1.0 / self.eigenvalue if self.eigenvalue != 0 else math.inf


@dataclass(frozen=True)
class SpuriousPole:
    """A pole that cannot be physical for this record, with the reason it was set apart.

    ``discrete`` is the one-sample discrete eigenvalue mu: a real mu stands for one pole, a
    complex one (listed with Im > 0 only) for a conjugate pair.
    """

    eigenvalue: complex
    reason: str
    discrete: complex = 0j

    @property
    def count(self) -> int:
        """Number of model poles this entry stands for (1 or 2)."""
        return 1 if self.discrete.imag == 0 else 2


@dataclass(frozen=True)
class IdentificationResult:
    """Modes (sorted by f_n), real poles (by time constant, slowest first) and rejected poles.

    ``order`` is the model order (number of poles, a complex pair counting 2); ``dt`` the
    sampling step [s]; ``window`` the (t_start, t_end) used [s]; ``offset`` the fitted static
    equilibrium per channel (None when the offset was not fitted); ``residual`` the relative
    RMS misfit of the modal model to the data; ``notes`` say how defaults were chosen and
    which channels were dropped.
    """

    modes: tuple[IdentifiedMode, ...]
    real_poles: tuple[RealPole, ...]
    spurious: tuple[SpuriousPole, ...]
    method: str
    order: int
    channels: tuple[str, ...]
    dt: float
    window: tuple[float, float]
    offset: Mapping[str, float] | None = None
    residual: float | None = None
    singular_values: tuple[float, ...] = ()
    notes: tuple[str, ...] = ()
    refined: bool = False  # poles from the output-error refinement (see identify)

    def to_json_dict(self) -> dict:
        """``{"modes": [...], "real_poles": [re, ...]}``: the public JSON schema."""
        return {
            "modes": [m.to_json_dict() for m in self.modes],
            "real_poles": [float(p.eigenvalue) for p in self.real_poles],
        }

    def with_names(self, names: Mapping[int, str]) -> "IdentificationResult":
        """A copy with ``modes[i].name = names[i]``."""
        modes = list(self.modes)
        for i, n in names.items():
            modes[i] = replace(modes[i], name=n)
        return replace(self, modes=tuple(modes))

    def normalised(self, reference_channel: str) -> "IdentificationResult":
        """A copy with every shape 1 at 0 deg in ``reference_channel`` (modes where that
        coefficient is zero keep their shape and get the flag "reference channel is zero")."""
        modes = []
        for m in self.modes:
            try:
                modes.append(m.normalised(reference_channel))
            except HisError:
                if reference_channel not in m.shape:
                    raise
                modes.append(replace(m, flags=m.flags + ("reference channel is zero",)))
        return replace(self, modes=tuple(modes))
