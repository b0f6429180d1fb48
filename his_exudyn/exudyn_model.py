"""The only place where Exudyn and the fluid meet.

Mechanical parts are ordinary Exudyn items (nodes, bodies, connectors, loads); the fluid
network is one ``NodeGenericODE1`` whose coordinates are the network states, scaled
(pressure deviation from the mean in MPa, flows in l/s) so that solver tolerances mean the
same for metres and pascals.  Two kinds of user function couple them:

* ``ObjectGenericODE1.rhsUserFunction``: the network's vectorised right-hand side, with strut
  compressions and rates read from the current mechanical coordinates;
* a zero-stiffness ``ObjectConnectorCartesianSpringDamper`` per strut whose
  ``springForceUserFunction`` returns the strut's pressure force ``G^T (p - p_ambient)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (LoadCoordinate, LoadForceVector, MarkerBodyPosition,
                                  MarkerNodeCoordinate, NodeGenericODE1, Node1D, NodePointGround,
                                  NodeRigidBody2D, ObjectConnectorCartesianSpringDamper,
                                  ObjectConnectorCoordinateSpringDamper, ObjectGenericODE1,
                                  ObjectMass1D, ObjectRigidBody2D, SensorNode)

from .road import RoadInput

#: rotation that points a Mass1D's axis along global y (wheels move vertically)
_ROT_Y = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]


@dataclass
class ExudynVehicle:
    """Handle of a vehicle built in an Exudyn system: item numbers and state maps."""

    mbs: object
    template: object
    road: dict
    dof_coords: list          # (node number, coordinate index) per template DOF
    dof_sign: np.ndarray      # sign mapping Exudyn coordinate -> template DOF
    ode1_node: int
    x0: np.ndarray            # fluid equilibrium state (SI)
    scale: np.ndarray         # fluid state = x0 + scale * exudyn coordinates
    sensors: dict = field(default_factory=dict)
    ode2_index: np.ndarray | None = None

    def finalize_indices(self):
        """Global ODE2 indices of the DOFs (valid after mbs.Assemble())."""
        sd = self.mbs.systemData
        self.ode2_index = np.array([sd.GetNodeLTGODE2(n)[k] for n, k in self.dof_coords])

    def fluid_state(self, xi) -> np.ndarray:
        return self.x0 + self.scale * np.asarray(xi)

    def dof_state(self, configuration=exu.ConfigurationType.Current):
        """Template DOFs q and their rates qd from the solver's current coordinates."""
        sd = self.mbs.systemData
        u = np.asarray(sd.GetODE2Coordinates(configuration))
        v = np.asarray(sd.GetODE2Coordinates_t(configuration))
        i = self.ode2_index
        return self.dof_sign * u[i], self.dof_sign * v[i]


def add_fluid_network(mbs, template, handle: ExudynVehicle) -> None:
    """Add the network's ODE1 node/object; strut kinematics come from ``handle.dof_state``."""
    net = template.network
    nf = net.n_states
    handle.x0 = net.equilibrium_state()
    handle.scale = net.scale.copy()
    n_ode1 = mbs.AddNode(NodeGenericODE1(referenceCoordinates=[0.0] * nf,
                                         initialCoordinates=[0.0] * nf,
                                         numberOfODE1Coordinates=nf))
    handle.ode1_node = n_ode1
    x0, scale, inv_scale = handle.x0, handle.scale, 1.0 / handle.scale
    kin, rhs = template.strut_kinematics, net.rhs

    def fluid_rhs(mbs_, t, itemNumber, xi):
        q, qd = handle.dof_state()
        z, zd = kin(q, qd)
        return (rhs(x0 + scale * np.asarray(xi), z, zd) * inv_scale).tolist()

    mbs.AddObject(ObjectGenericODE1(nodeNumbers=[n_ode1], rhsUserFunction=fluid_rhs))


def _strut_force_function(handle: ExudynVehicle, column: np.ndarray, p_offset: float):
    """springForceUserFunction returning the strut's pressure force (on marker 0 = body)."""
    idx = np.flatnonzero(column)
    coef = column[idx]
    x0, scale = handle.x0[idx], handle.scale[idx]
    const = -p_offset * coef.sum()

    def force(mbs_, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        xi = mbs_.GetNodeOutput(handle.ode1_node, exu.OutputVariableType.Coordinates)
        p = x0 + scale * np.asarray(xi)[idx]
        return [0.0, float(coef @ p) + const, 0.0]

    return force


def _tyre_force_function(road: RoadInput, kt: float, ct: float, preload: float):
    """springForceUserFunction of a tyre: force on the wheel coordinate is -returned value."""
    value, rate = road.value, road.rate

    def force(mbs_, t, itemNumber, u, v, stiffness, damping, offset):
        return kt * (u - value(t)) + ct * (v - rate(t)) - preload

    return force


def build_halfcar(template, mbs, road: dict[str, RoadInput]) -> ExudynVehicle:
    """Build the roll-plane half-car (template :class:`HalfCarRollPlane`) in ``mbs``."""
    g = template.g
    h_body, h_wheel = 0.6, 0.3   # reference heights [m]; only differences matter
    # sprung mass: rigid body in the x-y plane, coordinates (x, y, phi)
    n_body = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, h_body, 0.0]))
    o_body = mbs.AddObject(ObjectRigidBody2D(nodeNumber=n_body, mass=template.M,
                                             inertia=template.I))
    m_com = mbs.AddMarker(MarkerBodyPosition(bodyNumber=o_body, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(LoadForceVector(markerNumber=m_com, loadVector=[0.0, -template.M * g, 0.0]))
    n_ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
    handle = ExudynVehicle(mbs, template, road, [], np.ones(4), -1, np.zeros(0), np.zeros(0))
    wheel_nodes, struts = [], []
    for j, (side, x) in enumerate((("left", template.b), ("right", -template.b))):
        n_w = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        o_w = mbs.AddObject(ObjectMass1D(nodeNumber=n_w, mass=template.m,
                                         referencePosition=[x, h_wheel, 0.0], referenceRotation=_ROT_Y))
        wheel_nodes.append(n_w)
        m_wc = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_w, coordinate=0))
        m_wp = mbs.AddMarker(MarkerBodyPosition(bodyNumber=o_w, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddLoad(LoadCoordinate(markerNumber=m_wc, load=-template.m * g))
        # suspension spring: +f on the body point, -f on the wheel; preload via offset
        m_bs = mbs.AddMarker(MarkerBodyPosition(bodyNumber=o_body, localPosition=[x, 0.0, 0.0]))
        delta_ref = h_wheel - h_body
        mbs.AddObject(ObjectConnectorCartesianSpringDamper(
            markerNumbers=[m_bs, m_wp], stiffness=[0.0, template.ks, 0.0], damping=[0.0, 0.0, 0.0],
            offset=[0.0, delta_ref - template.F_spring0[j] / template.ks, 0.0]))
        # tyre to ground, road input inside the user function
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[m_ground, m_wc], stiffness=template.kt, damping=template.ct,
            springForceUserFunction=_tyre_force_function(road[side], template.kt, template.ct,
                                                         float(template.F_tyre0[j]))))
        # strut (cylinder) between body mount and wheel: pressure force from the fluid states
        xc = template.bc if side == "left" else -template.bc
        m_bc = mbs.AddMarker(MarkerBodyPosition(bodyNumber=o_body, localPosition=[xc, 0.0, 0.0]))
        struts.append((m_bc, m_wp, template.network.G[:, j]))
    handle.dof_coords = [(wheel_nodes[0], 0), (wheel_nodes[1], 0), (n_body, 1), (n_body, 2)]
    handle.body_node, handle.wheel_nodes = n_body, wheel_nodes
    add_fluid_network(mbs, template, handle)
    nn = template.network.n_nodes
    for m_bc, m_wp, column in struts:
        full = np.zeros(template.network.n_states)
        full[:nn] = column
        mbs.AddObject(ObjectConnectorCartesianSpringDamper(
            markerNumbers=[m_bc, m_wp], stiffness=[0.0, 0.0, 0.0], damping=[0.0, 0.0, 0.0],
            springForceUserFunction=_strut_force_function(handle, full,
                                                          template.network.ambient_pressure)))
    return handle


def _vertical_mass(mbs, mass: float, x: float, h: float, g: float):
    """A Node1D + ObjectMass1D moving along global y, with its weight; returns (node, coord marker)."""
    n = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=n, mass=mass, referencePosition=[x, h, 0.0],
                               referenceRotation=_ROT_Y))
    m = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    mbs.AddLoad(LoadCoordinate(markerNumber=m, load=-mass * g))
    return n, m


def build_quartercar(template, mbs, road: dict[str, RoadInput]) -> ExudynVehicle:
    """Build the quarter car (template :class:`QuarterCar`) from coordinate connectors."""
    g = template.g
    n_w, m_w = _vertical_mass(mbs, template.m, 0.0, 0.3, g)
    n_b, m_b = _vertical_mass(mbs, template.M, 0.0, 0.6, g)
    n_ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
    # coordinate connectors apply +f on marker 0 and -f on marker 1, f from (q1 - q0)
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[m_b, m_w], stiffness=template.ks, damping=0.0,
        offset=-template.F_spring0[0] / template.ks))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[m_ground, m_w], stiffness=template.kt, damping=template.ct,
        springForceUserFunction=_tyre_force_function(road["wheel"], template.kt, template.ct,
                                                     float(template.F_tyre0[0]))))
    handle = ExudynVehicle(mbs, template, road, [(n_w, 0), (n_b, 0)], np.ones(2), -1,
                           np.zeros(0), np.zeros(0))
    add_fluid_network(mbs, template, handle)
    column = np.zeros(template.network.n_states)
    column[:template.network.n_nodes] = template.network.G[:, 0]
    strut = _strut_force_function(handle, column, template.network.ambient_pressure)
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[m_b, m_w], stiffness=0.0, damping=0.0,
        springForceUserFunction=lambda mbs_, t, i, u, v, k, d, o: strut(mbs_, t, i, u, v, k, d, o)[1]))
    return handle


def add_sensors(handle: ExudynVehicle) -> dict:
    """Internal sensors for the DOFs (coordinates and rates) and all fluid states."""
    mbs = handle.mbs
    OVT = exu.OutputVariableType
    s = {}
    nodes = list(dict.fromkeys(n for n, _ in handle.dof_coords))
    for n in nodes:
        s[("u", n)] = mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, writeToFile=False,
                                               outputVariableType=OVT.Coordinates))
        s[("v", n)] = mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, writeToFile=False,
                                               outputVariableType=OVT.Coordinates_t))
    s["fluid"] = mbs.AddSensor(SensorNode(nodeNumber=handle.ode1_node, storeInternal=True,
                                          writeToFile=False, outputVariableType=OVT.Coordinates))
    handle.sensors = s
    return s
