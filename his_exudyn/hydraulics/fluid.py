"""Hydraulic oil properties."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Fluid:
    """Oil with bulk modulus ``beta(p) = bulk_modulus + bulk_modulus_slope (p - reference_pressure)``.

    bulk_modulus [Pa] at ``reference_pressure`` [Pa], density [kg/m^3], viscosity [Pa s].
    ``bulk_modulus_slope`` (dimensionless, d beta/dp) is 0 for the paper's constant modulus;
    mineral oils have about 5-11, taken up by the pressure-dependent option.
    """

    bulk_modulus: float
    density: float
    viscosity: float
    reference_pressure: float = 0.0
    bulk_modulus_slope: float = 0.0

    def beta(self, p):
        """Bulk modulus [Pa] at pressure p [Pa] (never below 1 % of the nominal value)."""
        b = self.bulk_modulus + self.bulk_modulus_slope * (np.asarray(p) - self.reference_pressure)
        return np.maximum(b, 0.01 * self.bulk_modulus)

    def dbeta_dp(self, p):
        """d beta / dp [-]."""
        b = self.bulk_modulus + self.bulk_modulus_slope * (np.asarray(p) - self.reference_pressure)
        return np.where(b > 0.01 * self.bulk_modulus, self.bulk_modulus_slope, 0.0)

    def strain(self, p):
        """Volumetric strain g(p) = integral of dp/beta from the reference pressure [-].

        An oil volume V at pressure p holds V (1 + g(p)) of oil measured at the reference
        pressure (linearised density); dg/dp = 1/beta exactly, which makes the node equations
        conserve stored oil.
        """
        dp = np.asarray(p) - self.reference_pressure
        if self.bulk_modulus_slope == 0.0:
            return dp / self.bulk_modulus
        k = self.bulk_modulus_slope
        return np.log(self.beta(p) / self.bulk_modulus) / k

    @property
    def wave_speed(self) -> float:
        """Speed of sound c = sqrt(beta/rho) [m/s] at the reference pressure."""
        return math.sqrt(self.bulk_modulus / self.density)
