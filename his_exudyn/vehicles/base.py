"""The vehicle template interface: what every template (half-car, full car) provides.

A template owns the mechanical layout (bodies, wheels, springs, tyres, strut mounts) and the
hydraulic layout (a :class:`~his_exudyn.hydraulics.Circuit` per fluid circuit, assembled into
one :class:`~his_exudyn.hydraulics.FluidNetwork`).  Analyses never look inside a template:
they use the generalised coordinates ``q`` it names, its constant mass matrix, its applied
forces and its strut kinematics, and :meth:`VehicleTemplate.build_exudyn` for simulation.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..hydraulics import FluidNetwork


class VehicleTemplate(ABC):
    #: generalised mechanical coordinates (displacements from static equilibrium, m or rad)
    dof_names: list[str]
    dof_units: list[str]
    #: road inputs, one per tyre, in the order of ``road`` arguments
    wheels: list[str]
    #: struts (hydraulic cylinders), in the order of the network's strut inputs
    struts: list[str]
    network: FluidNetwork
    #: named multibody motion patterns for mode classification:
    #: name -> (coefficients over dof_names, reference DOF for shape normalisation)
    mode_patterns: dict[str, tuple[dict[str, float], str]] = {}
    #: False when the Exudyn model's mass matrix changes with the configuration (a 3-D body's
    #: rotation coordinates): the solver's Newton matrix then re-reads it at every update
    constant_mass_matrix = True
    #: strut seal friction (:class:`~his_exudyn.vehicles.seal.SealFriction`, the same law on
    #: every strut) or None: no friction, and no extra work anywhere
    seal = None

    @abstractmethod
    def mass_matrix(self) -> np.ndarray:
        """Constant mass matrix [kg, kg m^2] in ``dof_names`` order."""

    @abstractmethod
    def applied_forces(self, q, qd, r, rd, F) -> np.ndarray:
        """Generalised forces (gravity, springs, tyres, struts) for road r, rd [m, m/s] per
        wheel and strut pressure forces F [N] on the body; zero at the static equilibrium.
        With seal friction the struts push the body with F + F_f(zdot)
        (:meth:`strut_total_forces`)."""

    @abstractmethod
    def applied_forces_jacobian(self, q, qd, r, rd, F):
        """(df/dq, df/dqd, df/dr, df/drd, df/dF) of :meth:`applied_forces`."""

    @abstractmethod
    def strut_kinematics(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """Strut compressions z [m] (wheel up relative to body) and their rates [m/s]."""

    @abstractmethod
    def strut_kinematics_jacobian(self, q, qd):
        """(dz/dq, dzdot/dq, dzdot/dqd)."""

    @abstractmethod
    def build_exudyn(self, mbs, road: dict):
        """Add the template's Exudyn items to ``mbs``; return an
        :class:`~his_exudyn.exudyn_model.ExudynVehicle` handle."""

    @property
    def n_dof(self) -> int:
        return len(self.dof_names)

    # ------------------------------------------------------------ seal friction (shared)
    def strut_total_forces(self, q, qd, F):
        """Strut forces on the body [N]: the pressure forces F plus the seal friction
        F_f(zdot) at the strut compression rates of (q, qd); F itself without friction.

        Templates call it first in :meth:`applied_forces` and use the result wherever the
        strut forces act (forces and lever arms)."""
        if self.seal is None:
            return F
        _, zd = self.strut_kinematics(q, qd)
        return np.asarray(F, float) + self.seal.force(zd)

    def add_seal_jacobian(self, q, qd, Kq, Kqd, KF):
        """(Kq, Kqd) with the seal friction's derivatives added (unchanged without friction).

        The template's jacobian evaluated at the total strut forces (:meth:`strut_total_forces`)
        already holds the geometric terms (lever arms turning with the body); the friction's
        own dependence adds ``KF diag(dF_f/dzdot) dzdot/dq`` and ``... dzdot/dqd``.
        """
        if self.seal is None:
            return Kq, Kqd
        _, zd = self.strut_kinematics(q, qd)
        _, Zdq, Zdqd = self.strut_kinematics_jacobian(q, qd)
        KD = np.asarray(KF, float) * self.seal.derivative(zd)[None, :]
        return Kq + KD @ Zdq, Kqd + KD @ Zdqd
