"""Strut seal friction: a smoothed Coulomb force plus an optional viscous part.

The piston and rod seals of a hydraulic strut rub on the cylinder: a force of roughly
constant size ``F_c`` against the sliding direction (Coulomb friction), on top of the
pressure force.  Per strut, on the body (positive up, the convention of the strut pressure
force; the wheel gets the opposite)::

    F_f(zdot) = F_c tanh(zdot / v_s) + c_s zdot

with ``zdot`` [m/s] the strut's compression rate (wheel up relative to body), ``F_c`` [N]
the Coulomb level (``cylinder.seal_friction``), ``v_s`` [m/s] the regularisation velocity
over which the force builds up (``cylinder.seal_friction_velocity``) and ``c_s`` [N s/m] a
viscous seal part (``cylinder.seal_viscous``).  A compressing strut (``zdot > 0``) is
resisted: the seal pushes the body up (``F_f > 0``) and the wheel down, like a damper, and
the seal dissipates ``F_f(zdot) zdot >= 0``.

Why tanh: the exact Coulomb law ``F_c sign(zdot)`` jumps at ``zdot = 0``; an implicit solver
with Newton iterations needs a continuous force with a continuous derivative.  tanh is
smooth, odd, bounded by ``F_c``, reaches 96 % of it at ``|zdot| = 2 v_s`` (99.9 % at
``4 v_s``: faster than atan-type laws, whose deficit decays only like ``v_s / zdot``), and
its slope at rest ``F_c / v_s`` is finite: near rest the seal is a stiff viscous damper of
``F_c / v_s + c_s`` [N s/m], which is what the linearisation sees.  Not modelled: sticking
(static friction above the sliding level, Stribeck dip) -- under a steady force ``F < F_c``
the regularised seal creeps at ``v_s atanh(F / F_c)`` instead of holding.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError


class SealFriction:
    """``F_f(zdot) = coulomb tanh(zdot / velocity) + viscous zdot`` per strut [N].

    coulomb: F_c [N] (>= 0); velocity: v_s [m/s] (> 0); viscous: c_s [N s/m] (>= 0).
    """

    def __init__(self, coulomb: float = 0.0, velocity: float = 0.005, viscous: float = 0.0):
        values = {"coulomb": (coulomb, "N"), "velocity": (velocity, "m/s"),
                  "viscous": (viscous, "N s/m")}
        for name, (v, unit) in values.items():
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if not ok or (v <= 0 if name == "velocity" else v < 0):
                need = "positive" if name == "velocity" else "finite and not negative"
                raise ParameterError(f"seal friction: {name} = {v!r} {unit} must be {need}")
        self.coulomb, self.velocity, self.viscous = float(coulomb), float(velocity), float(viscous)

    @classmethod
    def from_params(cls, params) -> "SealFriction | None":
        """The law of ``params["cylinder"]`` (seal_friction, seal_friction_velocity,
        seal_viscous), or None when it exerts no force (the default)."""
        cyl = params["cylinder"]
        seal = cls(cyl["seal_friction"], cyl["seal_friction_velocity"], cyl["seal_viscous"])
        return seal if seal.active else None

    @property
    def active(self) -> bool:
        """False when the law is identically zero (F_c = c_s = 0)."""
        return self.coulomb != 0.0 or self.viscous != 0.0

    @property
    def linear_damping(self) -> float:
        """dF_f/dzdot at rest [N s/m]: F_c / v_s + c_s."""
        return self.coulomb / self.velocity + self.viscous

    def force(self, zdot):
        """F_f [N] on the body for compression rates zdot [m/s] (scalar or array)."""
        zdot = np.asarray(zdot, float)
        return self.coulomb * np.tanh(zdot / self.velocity) + self.viscous * zdot

    def derivative(self, zdot):
        """dF_f/dzdot [N s/m] (scalar or array)."""
        t = np.tanh(np.asarray(zdot, float) / self.velocity)
        return (self.coulomb / self.velocity) * (1.0 - t * t) + self.viscous

    def power(self, zdot):
        """Dissipated power F_f(zdot) zdot [W] (>= 0)."""
        zdot = np.asarray(zdot, float)
        return self.force(zdot) * zdot

    def scalar_function(self):
        """``f(zdot) -> F_f`` on Python floats (math.tanh, constants bound): the form the
        Exudyn strut user functions call at every residual."""
        Fc, vs, cs, tanh = self.coulomb, self.velocity, self.viscous, math.tanh
        if cs == 0.0:
            return lambda zd: Fc * tanh(zd / vs)
        if Fc == 0.0:
            return lambda zd: cs * zd
        return lambda zd: Fc * tanh(zd / vs) + cs * zd

    def __repr__(self):
        return (f"SealFriction(coulomb={self.coulomb!r} N, velocity={self.velocity!r} m/s, "
                f"viscous={self.viscous!r} N s/m)")
