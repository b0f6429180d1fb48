"""Quarter car with one hydraulic strut: a template with a different netlist than the half-car.

Coordinates (from static equilibrium, positive up): ``y_w`` wheel [m], ``y_b`` body [m].
Body mass on a suspension spring and one strut "strut" to the wheel; the wheel on a tyre to
the road.  The strut's circuits are any netlist on strut "strut", e.g.
:func:`single_chamber_circuit` (one chamber, a valve, an accumulator).
"""

from __future__ import annotations

import numpy as np

from ..hydraulics import Accumulator, Chamber, Circuit, DamperValve, Fluid, FluidNetwork
from .base import VehicleTemplate
from .seal import SealFriction


def single_chamber_circuit(area: float, dead_length: float, resistance: float,
                           precharge_pressure: float, precharge_volume: float,
                           gas_index: float = 1.4, charge: str = "isothermal",
                           law: str = "polytropic", name: str = "C") -> Circuit:
    """A plunger strut: upper chamber -> damper valve -> gas accumulator."""
    return Circuit(name, [
        Chamber("chamber", "strut", "upper", area, dead_length),
        Accumulator("accumulator", precharge_pressure, precharge_volume, gas_index, charge, law=law),
        DamperValve("valve", "chamber", "accumulator", resistance),
    ])


class QuarterCar(VehicleTemplate):
    """Body mass [kg], wheel mass [kg], spring and tyre stiffness [N/m], tyre damping [N s/m],
    circuits on strut "strut", fluid, mean pressure and ambient pressure [Pa]; seal: the
    strut's :class:`~his_exudyn.vehicles.seal.SealFriction` (default None: no friction)."""

    dof_names = ["y_w", "y_b"]
    dof_units = ["m", "m"]
    wheels = ["wheel"]
    struts = ["strut"]
    mode_patterns = {"bounce": ({"y_b": 1.0}, "y_b"), "hop": ({"y_w": 1.0}, "y_w")}

    def __init__(self, body_mass: float, wheel_mass: float, spring_stiffness: float,
                 tyre_stiffness: float, circuits: list[Circuit], fluid: Fluid,
                 mean_pressure: float, tyre_damping: float = 0.0, gravity: float = 9.81,
                 ambient_pressure: float = 0.0, seal: SealFriction | None = None):
        self.M, self.m = body_mass, wheel_mass
        self.seal = seal if seal is not None and seal.active else None
        self.ks, self.kt, self.ct, self.g = spring_stiffness, tyre_stiffness, tyre_damping, gravity
        self.network = FluidNetwork(circuits, self.struts, fluid, mean_pressure, ambient_pressure)
        self.F_strut0 = self.network.strut_forces(self.network.equilibrium_state())
        self.F_spring0 = np.array([self.M * gravity - self.F_strut0[0]])
        self.F_tyre0 = np.array([(self.M + self.m) * gravity])

    def mass_matrix(self):
        return np.diag([self.m, self.M])

    def applied_forces(self, q, qd, r, rd, F):
        F = self.strut_total_forces(q, qd, F)   # + seal friction, if any
        Fs = self.F_spring0[0] + self.ks * (q[0] - q[1])
        Ft = self.F_tyre0[0] - self.kt * (q[0] - r[0]) - self.ct * (qd[0] - rd[0])
        return np.array([Ft - Fs - F[0] - self.m * self.g, Fs + F[0] - self.M * self.g])

    def applied_forces_jacobian(self, q, qd, r, rd, F):
        ks, kt, ct = self.ks, self.kt, self.ct
        Kq = np.array([[-ks - kt, ks], [ks, -ks]])
        Kqd = np.array([[-ct, 0.0], [0.0, 0.0]])
        Kr = np.array([[kt], [0.0]])
        Krd = np.array([[ct], [0.0]])
        KF = np.array([[-1.0], [1.0]])
        Kq, Kqd = self.add_seal_jacobian(q, qd, Kq, Kqd, KF)
        return Kq, Kqd, Kr, Krd, KF

    def strut_kinematics(self, q, qd):
        return np.array([q[0] - q[1]]), np.array([qd[0] - qd[1]])

    def strut_kinematics_jacobian(self, q, qd):
        Z = np.array([[1.0, -1.0]])
        return Z, np.zeros((1, 2)), Z.copy()

    def build_exudyn(self, mbs, road: dict):
        from ..exudyn_model import build_quartercar
        return build_quartercar(self, mbs, road)
