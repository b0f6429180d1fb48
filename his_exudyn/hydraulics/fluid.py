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
        k, b0 = self.bulk_modulus_slope, self.bulk_modulus
        b = b0 + k * dp
        b_min = 0.01 * b0
        # where beta is held at its 1 % floor the strain continues linearly (dg/dp = 1/b_min)
        dp_min = (b_min - b0) / k
        return np.where(b > b_min, np.log(np.maximum(b, b_min) / b0) / k,
                        np.log(0.01) / k + (dp - dp_min) / b_min)

    def strain_change(self, p0, dp):
        """g(p0 + dp) - g(p0) [-], accurate for small dp [Pa] (no cancellation)."""
        dp = np.asarray(dp, float)
        if self.bulk_modulus_slope == 0.0:
            return dp / self.bulk_modulus
        k, b_min = self.bulk_modulus_slope, 0.01 * self.bulk_modulus
        b0 = self.bulk_modulus + k * (np.asarray(p0, float) - self.reference_pressure)
        b = b0 + k * dp
        if np.all(b > b_min) and np.all(b0 > b_min):   # both ends above the floor
            return np.log1p(k * dp / b0) / k
        ok = np.minimum(b, b0) > b_min
        exact = np.log1p(np.where(ok, k * dp / np.maximum(b0, b_min), 0.0)) / k
        return np.where(ok, exact, self.strain(np.asarray(p0) + dp) - self.strain(p0))

    def pressure_change(self, p0, dg):
        """Inverse of :meth:`strain_change`: dp [Pa] with ``g(p0 + dp) - g(p0) = dg``."""
        dg = np.asarray(dg, float)
        if self.bulk_modulus_slope == 0.0:
            return dg * self.bulk_modulus
        k, b0 = self.bulk_modulus_slope, self.bulk_modulus
        b_min = 0.01 * b0
        b = b0 + k * (np.asarray(p0, float) - self.reference_pressure)   # beta(p0), unclipped
        if np.all(b > b_min):
            # log(beta(p) / beta(p0)) = k dg while beta stays above its 1 % floor
            dp = b * np.expm1(k * dg) / k
            dg_floor = np.log(b_min / b) / k
            if np.all(dg > dg_floor):
                return dp
            return np.where(dg > dg_floor, dp, (b_min - b) / k + (dg - dg_floor) * b_min)
        # p0 itself on the floor: invert the strain law of :meth:`strain` directly
        g = self.strain(p0) + dg
        g_floor = math.log(0.01) / k
        p = self.reference_pressure + np.where(
            g > g_floor, b0 * np.expm1(k * np.maximum(g, g_floor)) / k,
            (b_min - b0) / k + (g - g_floor) * b_min)
        return p - np.asarray(p0, float)

    @property
    def wave_speed(self) -> float:
        """Speed of sound c = sqrt(beta/rho) [m/s] at the reference pressure."""
        return math.sqrt(self.bulk_modulus / self.density)
