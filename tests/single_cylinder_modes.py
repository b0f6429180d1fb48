"""A one-DOF template for the modal tests: a mass on a spring with one plunger cylinder.

A mass m [kg] sits on a spring k [N/m] and damper c [N s/m] whose foot follows the road input
r ("base").  A single-acting cylinder (barrel fixed above, rod on the mass) has one full-bore
chamber of area A [m^2] and dead length L [m]; it is joined through one damper valve R
[Pa s/m^3] to a gas accumulator.  Coordinate y [m] (up from equilibrium) compresses the
chamber: z = y.  No gravity: the spring preload balances the mean pressure force.

Hand-derived (Laplace, deviations from equilibrium; C1 = A L / beta the chamber compliance,
C2 = V_gas / (n p_m) the gas compliance):

    C2 s P2 = (P1 - P2) / R,    C1 s P1 = A s Y - (P1 - P2) / R,
    m s^2 Y = -(c s + k)(Y - R_road) - A P1,

so the oil stiffness seen by the piston is A^2 (1 + R C2 s) / (C1 + C2 + R C1 C2 s) and

    char(s) = (m s^2 + c s + k)(C1 + C2 + R C1 C2 s) + A^2 (1 + R C2 s)   (a cubic),
    Y / R_road = (c s + k)(C1 + C2 + R C1 C2 s) / char(s).

The fourth eigenvalue is 0: the circuit conserves its oil (C1 p1 + C2 p2 - A y = const).
For R -> 0 the gas spring k_h = A^2 / (C1 + C2) ~ n p A^2 / V acts in parallel with k.
"""

from __future__ import annotations

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (LoadCoordinate, MarkerNodeCoordinate, Node1D, NodePointGround,
                                  ObjectConnectorCoordinateSpringDamper, ObjectMass1D)

from his_exudyn.exudyn_model import ExudynVehicle, add_fluid_network, strut_force_function
from his_exudyn.hydraulics import Accumulator, Chamber, Circuit, DamperValve, Fluid, FluidNetwork
from his_exudyn.vehicles.base import VehicleTemplate


class SingleCylinderMass(VehicleTemplate):
    dof_names = ["y"]
    dof_units = ["m"]
    wheels = ["base"]
    struts = ["strut"]
    mode_patterns = {"heave": ({"y": 1.0}, "y")}

    def __init__(self, m=300.0, k=2e4, c=0.0, area=5e-4, dead_length=0.1, resistance=1e9,
                 p0=5e5, V0=2e-4, n=1.4, pm=2e6, beta=1.4e9):
        self.m, self.k, self.c, self.area = m, k, c, area
        self.fluid = Fluid(beta, 870.0, 0.05, pm)
        circuit = Circuit("C", [Chamber("chamber", "strut", "upper", area, dead_length),
                                Accumulator("accumulator", p0, V0, n),
                                DamperValve("valve", "chamber", "accumulator", resistance)])
        self.network = FluidNetwork([circuit], self.struts, self.fluid, pm)
        self.F0 = float(self.network.strut_forces(self.network.equilibrium_state())[0])
        # hand-derived quantities of the module docstring
        self.C1 = area * dead_length / beta
        self.C2 = V0 * p0 / pm / (n * pm)   # isothermal charge, polytropic dynamics
        self.R = resistance

    # ---------------------------------------------------------------- template interface
    def mass_matrix(self):
        return np.array([[self.m]])

    def applied_forces(self, q, qd, r, rd, F):
        return np.array([-self.k * (q[0] - r[0]) - self.c * (qd[0] - rd[0]) - (F[0] - self.F0)])

    def applied_forces_jacobian(self, q, qd, r, rd, F):
        return (np.array([[-self.k]]), np.array([[-self.c]]), np.array([[self.k]]),
                np.array([[self.c]]), np.array([[-1.0]]))

    def strut_kinematics(self, q, qd):
        return np.array([q[0]]), np.array([qd[0]])

    def strut_kinematics_jacobian(self, q, qd):
        return np.array([[1.0]]), np.array([[0.0]]), np.array([[1.0]])

    def build_exudyn(self, mbs, road):
        n_mass = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=n_mass, mass=self.m,
                                   referencePosition=[0.0, 0.0, 0.0]))
        m_mass = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_mass, coordinate=0))
        n_ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
        base = road["base"]
        k, c = self.k, self.c

        def spring(mbs_, t, itemNumber, u, v, stiffness, damping, offset):
            # the connector applies -returned value on the mass coordinate
            return k * (u - base.value(t)) + c * (v - base.rate(t))

        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[m_ground, m_mass], stiffness=k, damping=c, springForceUserFunction=spring))
        handle = ExudynVehicle(mbs, self, road, [(n_mass, 0)], np.ones(1), -1, np.zeros(0),
                               np.zeros(0))
        add_fluid_network(mbs, self, handle)
        force = strut_force_function(handle, 0)
        F0 = self.F0

        def strut(mbs_, t, load):
            z = float(np.ravel(mbs_.GetNodeOutput(n_mass, exu.OutputVariableType.Coordinates))[0])
            return -(force(z) - F0)   # the pressure pushes the piston (mass) down

        mbs.AddLoad(LoadCoordinate(markerNumber=m_mass, load=0.0, loadUserFunction=strut))
        return handle

    # ---------------------------------------------------------------- hand results
    def characteristic_polynomial(self) -> np.ndarray:
        """Coefficients (highest power first) of char(s) of the module docstring."""
        m, c, k, A, C1, C2, R = self.m, self.c, self.k, self.area, self.C1, self.C2, self.R
        return np.array([m * R * C1 * C2,
                         m * (C1 + C2) + c * R * C1 * C2,
                         c * (C1 + C2) + k * R * C1 * C2 + A ** 2 * R * C2,
                         k * (C1 + C2) + A ** 2])

    def transfer_function(self, s: np.ndarray) -> np.ndarray:
        """Y / R_road at complex frequencies s [1/s]."""
        s = np.asarray(s, complex)
        C1, C2, R = self.C1, self.C2, self.R
        num = (self.c * s + self.k) * (C1 + C2 + R * C1 * C2 * s)
        return num / np.polyval(self.characteristic_polynomial(), s)
