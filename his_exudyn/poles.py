"""Modal quantities of a pole, shared by eigen-analysis and identification results.

Conventions: eigenvalue lambda [1/s]; undamped frequency ``f_n = |lambda|/2pi`` [Hz]; damped
frequency ``f_d = |Im lambda|/2pi`` [Hz]; damping ratio ``zeta = -Re lambda/|lambda|`` [-].
"""

from __future__ import annotations

import math


class PoleProperties:
    """Mixin for anything with a complex ``eigenvalue`` attribute [1/s]."""

    eigenvalue: complex

    @property
    def wn(self) -> float:
        """Undamped natural angular frequency |lambda| [rad/s]."""
        return abs(self.eigenvalue)

    @property
    def f_n_hz(self) -> float:
        """Undamped natural frequency |lambda|/2pi [Hz]."""
        return abs(self.eigenvalue) / (2 * math.pi)

    @property
    def f_d_hz(self) -> float:
        """Damped natural frequency |Im lambda|/2pi [Hz]."""
        return abs(complex(self.eigenvalue).imag) / (2 * math.pi)

    @property
    def zeta(self) -> float:
        """Damping ratio -Re(lambda)/|lambda| [-] (0 for a pole at the origin)."""
        a = abs(self.eigenvalue)
        return -complex(self.eigenvalue).real / a if a > 0 else 0.0
