"""The only place where Exudyn and the fluid meet.

Mechanical parts are ordinary Exudyn items (nodes, bodies, connectors, loads); the fluid
network is one ``NodeGenericODE1`` whose coordinates are the network's oil contents per node
and pipe flows, scaled (1 = the oil that raises a node's pressure by 1 MPa; flows in l/s) so
that solver tolerances mean the same for metres and pascals
(:mod:`his_exudyn.hydraulics.fast`: contents keep each closed circuit's oil to round-off).
Two kinds of user function couple them:

* ``ObjectGenericODE1.rhsUserFunction``: the network's content rates, folded into one
  matrix product plus the accumulator gas law, with the strut compressions from one read of
  the mechanical coordinates;
* a zero-stiffness ``ObjectConnectorCartesianSpringDamper`` per strut whose
  ``springForceUserFunction`` returns the strut's pressure force ``G^T (p - p_ambient)``,
  a few multiply-adds on the ODE1 coordinates and the strut's own compression (the chamber
  pressures follow from their oil content and the piston position), plus, with seal
  friction (``template.seal``), ``F_f`` of the connector's own velocity argument (the
  compression rate); without friction the user function is the friction-free one.

These run at every Newton residual (about 10^4 times per simulated second), so they avoid
per-call numpy work on tiny arrays: about 11 us per residual for all five user functions of
the half-car.  :class:`NewtonMatrix` gives the implicit solver its Newton matrix, cross
terms included, from the template's analytic derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (LoadCoordinate, LoadForceVector, MarkerBodyPosition,
                                  MarkerNodeCoordinate, NodeGenericODE1, Node1D, NodePointGround,
                                  NodeRigidBody2D, ObjectConnectorCartesianSpringDamper,
                                  ObjectConnectorCoordinateSpringDamper, ObjectGenericODE1,
                                  ObjectMass1D, ObjectRigidBody2D, SensorNode)

from .hydraulics.fast import ScaledContentRHS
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
    x0: np.ndarray            # fluid equilibrium state (SI pressures and flows)
    scale: np.ndarray         # SI pressure/flow per scaled unit (1 MPa, 1 l/s)
    sensors: dict = field(default_factory=dict)
    ode2_index: np.ndarray | None = None
    fluid_rhs: ScaledContentRHS | None = None   # the ODE1 right-hand side (scaled contents)
    kinematics: object = None  # f(u, v) -> (z, zdot) from Exudyn ODE2 coordinates and velocities
    strut_rows: object = None  # optional vectorised strut kinematics f(Q, QD) -> (Z, ZD) on records

    def finalize_indices(self):
        """Global ODE2 indices of the DOFs (valid after mbs.Assemble())."""
        sd = self.mbs.systemData
        self.ode2_index = np.array([sd.GetNodeLTGODE2(n)[k] for n, k in self.dof_coords])

    def fluid_state(self, xi, z) -> np.ndarray:
        """SI fluid state ``[p, Q]`` from the ODE1 coordinates xi and strut compressions z
        (rows of samples allowed)."""
        return self.fluid_rhs.pressure_state(xi, z)

    def fluid_coordinates(self, x, z) -> np.ndarray:
        """ODE1 coordinates for SI fluid state x at strut compressions z."""
        return self.fluid_rhs.coordinates(x, z)

    def dof_state(self, configuration=exu.ConfigurationType.Current):
        """Template DOFs q and their rates qd from the solver's current coordinates."""
        sd = self.mbs.systemData
        u = np.asarray(sd.GetODE2Coordinates(configuration))
        v = np.asarray(sd.GetODE2Coordinates_t(configuration))
        i = self.ode2_index
        return self.dof_sign * u[i], self.dof_sign * v[i]


def add_fluid_network(mbs, template, handle: ExudynVehicle, kinematics=None) -> None:
    """Add the network's ODE1 node/object.

    kinematics: optional ``f(u, v) -> (z, zdot)`` from Exudyn's ODE2 coordinates and velocities
    (a template's closed form, built where its Exudyn layout is known); default: the template's
    ``strut_kinematics`` on the DOFs mapped through ``handle.ode2_index``.  The strut forces
    are added by the caller (:func:`strut_force_function`), on connectors of its layout.
    """
    net = template.network
    nf = net.n_states
    handle.x0 = net.equilibrium_state()
    handle.scale = net.scale.copy()
    handle.fluid_rhs = ScaledContentRHS(net, handle.scale)
    n_ode1 = mbs.AddNode(NodeGenericODE1(referenceCoordinates=[0.0] * nf,
                                         initialCoordinates=[0.0] * nf,
                                         numberOfODE1Coordinates=nf))
    handle.ode1_node = n_ode1
    rhs = handle.fluid_rhs.function
    kin = handle.kinematics = kinematics or _template_kinematics(handle)
    sd = mbs.systemData

    def fluid_rhs(mbs_, t, itemNumber, xi):
        # one read of the mechanical state per call (not one per quantity)
        z, _ = kin(sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t())
        return rhs(xi, z)

    mbs.AddObject(ObjectGenericODE1(nodeNumbers=[n_ode1], rhsUserFunction=fluid_rhs))


def _template_kinematics(handle: ExudynVehicle):
    """Strut (z, zdot) from Exudyn coordinates through the template's own kinematics."""
    kin = handle.template.strut_kinematics

    def f(u, v):
        if handle.ode2_index is None:  # first call after mbs.Assemble()
            handle.finalize_indices()
        i, s = handle.ode2_index, handle.dof_sign
        return kin(s * u[i], s * v[i])

    return f


def strut_force_function(handle: ExudynVehicle, j: int):
    """``force(zj) -> F`` [N]: strut j's pressure force on the body at the solver's current
    ODE1 coordinates, for the strut's compression zj [m] (from the connector's own
    displacement argument, so the user function reads nothing else).

    Folded networks: ``F = F0 + sum(c_k xi_k) + d zj``, a few multiply-adds
    (:meth:`ScaledContentRHS.strut_force_function`).
    """
    sd = handle.mbs.systemData
    f = handle.fluid_rhs.strut_force_function(j)
    offset: list[int] = []

    def force(zj):
        if not offset:  # global ODE1 index of the fluid node, known once the system is assembled
            offset.append(int(sd.GetNodeLTGODE1(handle.ode1_node)[0]))
        return f(sd.GetODE1Coordinates(), offset[0], zj)   # current (Newton / stage) state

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
    # reference heights [m]: body and wheels on one level, so that the strut compression
    # taken from marker positions (see _cartesian_strut) carries no round-off of a height
    # offset: 1e-16 m of it is 1e-9 N through the hydraulic stiffness (~3e7 N/m), which
    # kept Newton's residual above its absolute tolerance once a run had settled
    h_body, h_wheel = 0.0, 0.0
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
        struts.append((m_bc, m_wp, j))
    handle.dof_coords = [(wheel_nodes[0], 0), (wheel_nodes[1], 0), (n_body, 1), (n_body, 2)]
    handle.body_node, handle.wheel_nodes = n_body, wheel_nodes
    kin = _halfcar_kinematics(handle, template.bc)
    handle.strut_rows = kin.rows
    add_fluid_network(mbs, template, handle, kin)
    for m_bc, m_wp, j in struts:
        mbs.AddObject(ObjectConnectorCartesianSpringDamper(
            markerNumbers=[m_bc, m_wp], stiffness=[0.0, 0.0, 0.0], damping=[0.0, 0.0, 0.0],
            springForceUserFunction=_cartesian_strut(strut_force_function(handle, j),
                                                     h_wheel - h_body, template.seal)))
    return handle


def _cartesian_strut(force, delta_ref: float, seal=None, axis: int = 1):
    """springForceUserFunction of a vertical strut between a body mount (marker 0) and a
    wheel (marker 1), the global ``axis`` vertical (y: 1, the half car; x: 0, the full car):
    the displacement is marker 1 minus marker 0, so its vertical component is the strut
    compression plus the reference height difference ``delta_ref`` [m], and the vertical
    component of the velocity the compression rate, which gives the seal friction
    (:class:`~his_exudyn.vehicles.seal.SealFriction` or None)."""

    if seal is None:
        def f(mbs_, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            out = [0.0, 0.0, 0.0]
            out[axis] = float(force(displacement[axis] - delta_ref))
            return out
        return f
    friction = seal.scalar_function()

    def f_seal(mbs_, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        out = [0.0, 0.0, 0.0]
        out[axis] = float(force(displacement[axis] - delta_ref)) + friction(velocity[axis])
        return out

    return f_seal


def _halfcar_kinematics(handle: ExudynVehicle, bc: float):
    """Strut compressions and rates of the half-car from Exudyn coordinates, in floats.

    The same exact 2-D geometry as ``HalfCarRollPlane.strut_kinematics`` (wheel minus body
    mount at +-bc; DOF signs are +1 in this layout), without building small arrays: it runs at
    every residual.  ``kin.rows(Q, QD)`` evaluates it on whole records (template DOFs in
    columns) for the result arrays.
    """
    idx: list[int] = []

    def strut(wl, wr, yb, th, vwl, vwr, vyb, vth, sin, cos):
        s, c = bc * sin(th), bc * cos(th)
        return (wl - yb - s, wr - yb + s), (vwl - vyb - c * vth, vwr - vyb + c * vth)

    def kin(u, v):
        if not idx:  # first call after mbs.Assemble(): global indices are known from then on
            if handle.ode2_index is None:
                handle.finalize_indices()
            idx.extend(int(i) for i in handle.ode2_index)
        a, b, c, d = idx
        u, v = u.tolist(), v.tolist()   # Python floats: cheaper arithmetic than numpy scalars
        return strut(u[a], u[b], u[c], u[d], v[a], v[b], v[c], v[d], math.sin, math.cos)

    def rows(Q, QD):
        z, zd = strut(*Q.T, *QD.T, np.sin, np.cos)
        return np.column_stack(z), np.column_stack(zd)

    kin.rows = rows
    return kin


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
    strut = strut_force_function(handle, 0)
    # coordinate connector: u = wheel - body coordinate = the strut compression, v its rate
    if template.seal is None:
        user = lambda mbs_, t, i, u, v, k, d, o: strut(u)   # noqa: E731
    else:
        friction = template.seal.scalar_function()
        user = lambda mbs_, t, i, u, v, k, d, o: strut(u) + friction(v)   # noqa: E731
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[m_b, m_w], stiffness=0.0, damping=0.0, springForceUserFunction=user))
    return handle


class NewtonMatrix:
    """The Newton matrix of Exudyn's implicit solver, assembled from the template's analytic
    derivatives instead of system-wide numerical differentiation.

    Exudyn's generalized-alpha Newton step solves ``J dx = r`` with, for ODE2 rows (scaled by
    ``s2 = beta h^2``) and ODE1 rows (trapezoidal rule)::

        J = [[(1-am)/(1-af) M - s2 (dF/du + g' dF/dv),   -s2 dF/dxi     ],
             [d(xi_t)/du + g' d(xi_t)/dv,                 d(xi_t)/dxi - 2/h]]

    with ``g' = gamma/(h beta)`` (CSolverImplicitSecondOrder.ComputeNewtonJacobian).  The
    mechanical derivatives come from ``applied_forces_jacobian`` and
    ``strut_kinematics_jacobian`` of the template, the fluid ones from
    :meth:`ScaledContentRHS.jacobian` and :meth:`ScaledContentRHS.strut_force_jacobian`
    (the strut forces depend on the compressions too: the hydraulic stiffness).  The column
    sums of a circuit's ODE1 rows are exactly -2/h, so every Newton iterate keeps the
    circuit's oil.  Exact where the numerical one has O(1e-7) errors (which
    breaks the mirror symmetry of the two circuits at the level of the Newton tolerance), at
    a third of its cost (~35 us against ~100 us for the half-car).  Exudyn coordinates that are no template DOF (the body's lateral
    coordinate) carry mass only.
    """

    def __init__(self, handle: ExudynVehicle, road: dict[str, RoadInput], mass_matrix):
        sd = handle.mbs.systemData
        self.n2, self.n1 = sd.ODE2Size(), sd.ODE1Size()
        if sd.SystemSize() != self.n2 + self.n1:
            raise ValueError("NewtonMatrix: models with algebraic (constraint) coordinates are "
                             "not supported")
        self.handle, self.template = handle, handle.template
        if handle.ode2_index is None:
            handle.finalize_indices()
        self.idx = np.asarray(handle.ode2_index, int)
        self.sign = np.asarray(handle.dof_sign, float)
        self.fidx = self.n2 + np.asarray(sd.GetNodeLTGODE1(handle.ode1_node), int)
        self.M = np.asarray(mass_matrix, float)
        # a 3-D body's mass matrix changes with its rotation coordinates: re-read it per call
        self.constant_mass = bool(self.template.constant_mass_matrix)
        self.roads = [road[w] for w in self.template.wheels]
        self.ii = np.ix_(self.idx, self.idx)
        self.i_f = np.ix_(self.idx, self.fidx)
        self.f_i = np.ix_(self.fidx, self.idx)
        self.ff = np.ix_(self.fidx, self.fidx)
        self.diag_f = (self.fidx, self.fidx)
        self._base: tuple | None = None   # (alpha factors, zero matrix with the mass block)

    def __call__(self, solver) -> np.ndarray:
        """The matrix at the solver's current state, step size and time."""
        sd = self.handle.mbs.systemData
        h = solver.it.currentStepSize
        beta, gamma, am, af = solver.newmarkBeta, solver.newmarkGamma, solver.alphaM, solver.alphaF
        s2, gp = beta * h * h, gamma / (h * beta)
        if not self.constant_mass:
            self.M = np.asarray(solver.GetSystemMassMatrix(), float)
            self._base = None
        if self._base is None or self._base[0] != (am, af):
            base = np.zeros((self.n2 + self.n1,) * 2)
            base[:self.n2, :self.n2] = ((1.0 - am) / (1.0 - af)) * self.M   # betaPrime s2 M
            self._base = ((am, af), base)
        J = self._base[1].copy()
        t = solver.it.currentTime
        u, v = np.asarray(sd.GetODE2Coordinates()), np.asarray(sd.GetODE2Coordinates_t())
        xi = np.asarray(sd.GetODE1Coordinates())[self.fidx - self.n2]
        S = self.sign
        q, qd = S * u[self.idx], S * v[self.idx]
        r = np.array([w.value(t) for w in self.roads])
        rd = np.array([w.rate(t) for w in self.roads])
        tpl = self.template
        z, _ = tpl.strut_kinematics(q, qd)
        fluid = self.handle.fluid_rhs
        x = fluid.pressure_state(xi, z)
        Kq, Kqd, _, _, KF = tpl.applied_forces_jacobian(q, qd, r, rd, fluid.net.strut_forces(x))
        Zq, _, _ = tpl.strut_kinematics_jacobian(q, qd)
        Jf, Jz = fluid.jacobian(xi, z, x)
        Fxi, Fz = fluid.strut_force_jacobian(xi, z, x)
        SS = S[:, None] * S[None, :]
        J[self.ii] -= s2 * SS * (Kq + KF @ Fz @ Zq + gp * Kqd)
        J[self.i_f] = -s2 * S[:, None] * (KF @ Fxi)
        J[self.f_i] = (Jz @ Zq) * S[None, :]
        J[self.ff] = Jf
        J[self.diag_f] -= 2.0 / h
        return J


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
