"""Linearisation of a vehicle model at its static equilibrium: ``dX/dt = A X + Br r + Brd rdot``.

``X = [q, qd, x_f]`` (SI, deviations from the static equilibrium): the template's mechanical
DOFs, their rates, then every fluid state (node pressures [Pa], pipe-element flows [m^3/s]).
The road enters each tyre as displacement ``r`` [m] and, through the tyre damper, as rate
``rdot`` [m/s]; the input vector is ``u = [r_<wheel>..., rdot_<wheel>...]`` and
``B = [Br, Brd]``.  Outputs ``y = C X + D u``: the mechanical DOFs, the strut travels
``z_<strut>`` [m] (compression, wheel up relative to body) and the chamber pressures
(deviation from the static pressure [Pa]).

Two independent paths give ``A, Br, Brd``:

* ``"analytic"``: the exact Jacobian of the netlist assembly and the template's mechanics
  (:meth:`CoupledStateSpace.jacobian`);
* ``"exudyn"``: central differences of the state derivative evaluated by Exudyn itself
  (``MainSolverExplicit``: mass matrix, ODE2 and ODE1 right-hand sides) on the model that
  ``template.build_exudyn`` builds.  Exudyn's own ``ComputeLinearizedSystem`` cannot be used:
  it ignores ODE1 coordinates and stiffness inside user functions (NOTES section 6).

Eigen-analysis works on the scaled state ``xi = S^-1 X`` (``S``: 1 for mechanical states,
1e6 for pressures (MPa), 1e-3 for flows (l/s)), which brings the entries of ``A`` to comparable
size.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import HisError
from ..road import RoadInput
from ..vehicles.base import VehicleTemplate
from .statespace import CoupledStateSpace

#: central-difference step of the Exudyn path, in scaled state units (m, rad, m/s, MPa, l/s):
#: large enough that round-off (~1e-16 of forces near 1e4 N) stays below 1e-9 relative, small
#: enough that the only nonlinearities (gas law, rotation) add less than 1e-10.
EXUDYN_STEP = 1e-5


@dataclass
class LinearModel:
    """The linearised model ``dX/dt = A X + B u``, ``y = C X + D u`` (SI) with names.

    ``Br`` (per m of road height) and ``Brd`` (per m/s of road rate) are the two halves of
    ``B``; ``x0`` the equilibrium (absolute pressures); ``scale`` the state scaling ``S``;
    ``method`` the path that gave A ("analytic" | "exudyn").
    """

    A: np.ndarray
    Br: np.ndarray
    Brd: np.ndarray
    C: np.ndarray
    states: list[str]
    state_units: list[str]
    outputs: list[str]
    output_units: list[str]
    wheels: list[str]
    x0: np.ndarray
    scale: np.ndarray
    n_dof: int
    method: str = "analytic"
    vehicle: VehicleTemplate | None = field(default=None, repr=False)
    info: dict = field(default_factory=dict)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def inputs(self) -> list[str]:
        return [f"r_{w}" for w in self.wheels] + [f"rdot_{w}" for w in self.wheels]

    @property
    def input_units(self) -> list[str]:
        return ["m"] * len(self.wheels) + ["m/s"] * len(self.wheels)

    @property
    def B(self) -> np.ndarray:
        return np.hstack((self.Br, self.Brd))

    @property
    def D(self) -> np.ndarray:
        # every output is a combination of states: no direct feed-through of the road
        return np.zeros((self.C.shape[0], 2 * len(self.wheels)))

    def scaled(self):
        """(As, Brs, Brds, Cs) for the scaled state ``xi = S^-1 X``."""
        S = self.scale
        return (self.A * S[None, :] / S[:, None], self.Br / S[:, None], self.Brd / S[:, None],
                self.C * S[None, :])

    def displacement_realisation(self):
        """(A, B_u, C, D_u) with the road displacement ``r`` as the only input.

        With ``X' = X - Brd r`` the rate input disappears: ``dX'/dt = A X' + (Br + A Brd) r``,
        ``y = C X' + C Brd r``.  Same transfer function ``C (sI-A)^-1 (Br + s Brd)``; the
        state X' differs from X only in the wheel velocities (by ``c_t r / m``).
        """
        return self.A, self.Br + self.A @ self.Brd, self.C, self.C @ self.Brd

    def output_index(self, name: str) -> int:
        try:
            return self.outputs.index(name)
        except ValueError:
            raise HisError(f"unknown output '{name}' (outputs: {', '.join(self.outputs)})") from None

    def to_npz(self, path: str | Path) -> Path:
        """Write A, B, C, D with state, input and output names and units (atomic ``.npz``).

        ``B`` columns are ``r_<wheel>`` [m] then ``rdot_<wheel>`` [m/s]; ``B_disp``/``D_disp``
        are the displacement-only realisation (see :meth:`displacement_realisation`), so
        ``scipy.signal.StateSpace(A, B_disp, C, D_disp)`` is the response to road height.
        """
        from ..fileio import atomic_path
        path = Path(path)
        if path.suffix.lower() != ".npz":
            raise HisError(f"--export {path}: expected a file name ending in .npz")
        _, Bu, _, Du = self.displacement_realisation()
        arrays = dict(
            A=self.A, B=self.B, C=self.C, D=self.D, B_disp=Bu, D_disp=Du,
            states=np.array(self.states), state_units=np.array(self.state_units),
            inputs=np.array(self.inputs), input_units=np.array(self.input_units),
            inputs_disp=np.array([f"r_{w}" for w in self.wheels]),
            outputs=np.array(self.outputs), output_units=np.array(self.output_units),
            x0=self.x0, state_scale=self.scale, method=np.array(self.method),
            description=np.array(
                "Linearised HIS vehicle at static equilibrium, SI units: dX/dt = A X + B u, "
                "y = C X + D u; X = deviation from x0 (states); u = [road displacement r, road "
                "rate rdot] per wheel (inputs); B_disp, D_disp: realisation with u = r only "
                "(state X - B[:, rdot] r); state_scale S makes S^-1 A S well conditioned."))
        try:
            with atomic_path(path) as tmp:
                np.savez(tmp, **arrays)
        except OSError as exc:
            raise HisError(f"--export {path}: cannot write: {exc.strerror or exc}") from None
        return path


# ---------------------------------------------------------------- the analytic path
def analytic_jacobian(vehicle: VehicleTemplate):
    """(A, Br, Brd) at the static equilibrium from the exact netlist/mechanics Jacobian."""
    ss = CoupledStateSpace(vehicle)
    nw = len(vehicle.wheels)
    return ss.jacobian(0.0, ss.equilibrium(), np.zeros(nw), np.zeros(nw), with_input=True)


# ---------------------------------------------------------------- the Exudyn path
class _HeldRoad(RoadInput):
    """A road input held at a settable displacement r [m] and rate rd [m/s]."""

    def __init__(self):
        self.r = 0.0
        self.rd = 0.0

    def value(self, t):
        return self.r

    def rate(self, t):
        return self.rd


class ExudynStateDerivative:
    """``dX/dt`` (template state order, SI) evaluated by Exudyn on ``vehicle.build_exudyn``.

    Works for any template whose ``build_exudyn`` returns an ExudynVehicle handle.  ODE2
    coordinates that are not template DOFs (e.g. the idle lateral coordinate of a planar
    body) are held at their initial values and their accelerations are dropped;
    ``idle_acceleration`` records how strongly they were driven (0 for a clean model).
    """

    def __init__(self, vehicle: VehicleTemplate):
        import exudyn as exu
        self._exu = exu
        self.vehicle = vehicle
        self.roads = {w: _HeldRoad() for w in vehicle.wheels}
        self.sc = exu.SystemContainer()   # kept: the system dies with its container
        self.mbs = self.sc.AddSystem()
        self.handle = vehicle.build_exudyn(self.mbs, self.roads)
        self.mbs.Assemble()
        self.handle.finalize_indices()
        sd = self.mbs.systemData
        self.n2, self.n1 = sd.ODE2Size(), sd.ODE1Size()
        self.idx = np.asarray(self.handle.ode2_index, int)
        self.sign = np.asarray(self.handle.dof_sign, float)
        self.fidx = np.asarray(sd.GetNodeLTGODE1(self.handle.ode1_node), int)
        if self.n1 != len(self.fidx) or len(self.fidx) != vehicle.network.n_states:
            raise HisError(f"Exudyn model of {type(vehicle).__name__} has {self.n1} ODE1 "
                           f"coordinates but the fluid network has {vehicle.network.n_states}")
        init = exu.ConfigurationType.Initial
        self.u0 = np.array(sd.GetODE2Coordinates(init))
        self.v0 = np.array(sd.GetODE2Coordinates_t(init))
        self.xi0 = np.array(sd.GetODE1Coordinates(init))
        self.idle = np.setdiff1d(np.arange(self.n2), self.idx)
        self.idle_acceleration = 0.0
        st = exu.SimulationSettings()
        st.timeIntegration.solverType = exu.DynamicSolverType.RK44  # any explicit solver
        st.timeIntegration.numberOfSteps = 1
        st.timeIntegration.endTime = 1e-3
        st.timeIntegration.verboseMode = 0
        st.solution.file.write = False
        st.show.computationTime = False
        st.show.statistics = False
        self.solver = exu.MainSolverExplicit()
        self.solver.InitializeSolver(self.mbs, st)

    def __call__(self, X: np.ndarray, r: np.ndarray, rd: np.ndarray) -> np.ndarray:
        n = self.vehicle.n_dof
        q, qd, xf = X[:n], X[n:2 * n], X[2 * n:]
        for w, rv, rdv in zip(self.vehicle.wheels, r, rd):
            self.roads[w].r, self.roads[w].rd = float(rv), float(rdv)
        u, v, xi = self.u0.copy(), self.v0.copy(), self.xi0.copy()
        u[self.idx] += self.sign * q
        v[self.idx] += self.sign * qd
        z, zd = self.vehicle.strut_kinematics(q, qd)
        xi[self.fidx] = self.handle.fluid_coordinates(xf, z)   # Exudyn integrates oil contents
        sd, s, mbs = self.mbs.systemData, self.solver, self.mbs
        sd.SetODE2Coordinates(u.tolist())
        sd.SetODE2Coordinates_t(v.tolist())
        sd.SetODE1Coordinates(xi.tolist())
        s.ComputeMassMatrix(mbs)
        M = np.array(s.GetSystemMassMatrix())
        # the residual holds nODE2 + nODE1 + nAE entries and each call writes only its part
        s.ComputeODE2RHS(mbs)
        f2 = np.array(s.GetSystemResidual())[:self.n2]
        s.ComputeODE1RHS(mbs)
        f1 = np.array(s.GetSystemResidual())[self.n2:self.n2 + self.n1]
        acc = np.linalg.solve(M, f2)
        if len(self.idle):
            self.idle_acceleration = max(self.idle_acceleration, float(np.abs(acc[self.idle]).max()))
        # content rates -> pressure rates (C dp/dt = dm/dt + piston source)
        ydot = self.handle.fluid_rhs.cscale * f1[self.fidx]
        xfdot = self.vehicle.network.pressure_rates(xf, z, zd, ydot)
        return np.concatenate((qd, self.sign * acc[self.idx], xfdot))


def exudyn_jacobian(vehicle: VehicleTemplate, step: float = EXUDYN_STEP):
    """(A, Br, Brd, info) by central differences of Exudyn's state derivative at equilibrium.

    ``step`` is in scaled units (m, rad, m/s, MPa, l/s; m and m/s for the road); ``info``
    holds the largest acceleration of idle Exudyn coordinates seen (should be 0).
    """
    f = ExudynStateDerivative(vehicle)
    ss = CoupledStateSpace(vehicle)
    X0 = ss.equilibrium()
    # rates (DOF rates and the road rate) see the seal friction's tanh, which bends over its
    # regularisation velocity v_s: a step of 2e-4 v_s keeps the central difference's error
    # (step / v_s)^2 / 3 at 1e-8 (the fixed step gave 1.3e-6 at v_s = 5 mm/s)
    seal = getattr(vehicle, "seal", None)
    rate_step = min(step, 2e-4 * seal.velocity) if seal is not None else step
    n = vehicle.n_dof
    S = np.r_[np.ones(n), np.full(n, rate_step / step), vehicle.network.scale]
    nw = len(vehicle.wheels)
    r0 = np.zeros(nw)
    A = np.empty((len(X0), len(X0)))
    for j in range(len(X0)):
        dX = np.zeros_like(X0)
        dX[j] = step * S[j]
        A[:, j] = (f(X0 + dX, r0, r0) - f(X0 - dX, r0, r0)) / (2 * dX[j])
    Br, Brd = np.empty((len(X0), nw)), np.empty((len(X0), nw))
    for j in range(nw):
        e = np.zeros(nw)
        e[j] = step
        Br[:, j] = (f(X0, e, r0) - f(X0, -e, r0)) / (2 * step)
        Brd[:, j] = (f(X0, r0, e * rate_step / step) - f(X0, r0, -e * rate_step / step)) / (2 * rate_step)
    return A, Br, Brd, {"idle_acceleration": f.idle_acceleration}


# ---------------------------------------------------------------- outputs, invariants
def output_matrix(vehicle: VehicleTemplate):
    """C [SI] and output names/units: DOFs, strut travels, chamber pressure deviations."""
    n, net = vehicle.n_dof, vehicle.network
    nx = 2 * n + net.n_states
    rows, names, units = [], [], []
    for i, (d, u) in enumerate(zip(vehicle.dof_names, vehicle.dof_units)):
        row = np.zeros(nx)
        row[i] = 1.0
        rows.append(row), names.append(d), units.append(u)
    Zq, _, _ = vehicle.strut_kinematics_jacobian(np.zeros(n), np.zeros(n))
    for j, s in enumerate(vehicle.struts):
        row = np.zeros(nx)
        row[:n] = Zq[j]
        rows.append(row), names.append(f"z_{s}"), units.append("m")
    for i, node in enumerate(net.nodes):
        if node.kind == "chamber":
            row = np.zeros(nx)
            row[2 * n + i] = 1.0
            rows.append(row), names.append(node.label), units.append("Pa")
    return np.array(rows), names, units


def conservation_matrix(vehicle: VehicleTemplate):
    """Rows ``W_c = d(oil stored in circuit c)/dX`` [m^3 per state unit] and circuit names.

    Each closed circuit conserves its oil (:meth:`FluidNetwork.stored_oil`), so ``W A = 0``:
    these are the model's zero eigenvalues.  dm/dp is the node compliance; dm/dz the
    displacement of the chambers (times 1 + g(p) with volume coupling).
    """
    n, net = vehicle.n_dof, vehicle.network
    x = net.equilibrium_state()
    p = x[:net.n_nodes]
    z, _ = vehicle.strut_kinematics(np.zeros(n), np.zeros(n))
    Zq, _, _ = vehicle.strut_kinematics_jacobian(np.zeros(n), np.zeros(n))
    C = net.compliance(p, z)
    fac = np.where(net.coupled, 1.0 + net.fluid.strain(p), 1.0)
    W = np.zeros((len(net.circuits), 2 * n + net.n_states))
    for c in range(len(net.circuits)):
        on = net.circuit_of_node == c
        W[c, :n] = -((net.G * fac[:, None])[on].sum(axis=0)) @ Zq
        W[c, 2 * n:2 * n + net.n_nodes] = np.where(on, C, 0.0)
    return W, [c.name for c in net.circuits]


def relative_difference(A1: np.ndarray, A2: np.ndarray) -> float:
    """Largest row-wise relative difference ``max_ij |A1-A2|_ij / max_j |A2|_ij``.

    Row-wise, so that the mechanical rows are not judged against the much larger entries of
    the stiff fluid rows.
    """
    ref = np.abs(A2).max(axis=1, keepdims=True)
    ref[ref == 0] = 1.0
    return float((np.abs(A1 - A2) / ref).max())


# ---------------------------------------------------------------- entry point
def linearize(vehicle: VehicleTemplate, method: str = "analytic") -> LinearModel:
    """The linear model of ``vehicle`` at its static equilibrium.

    method "analytic" (exact Jacobian, default) or "exudyn" (differences through Exudyn).
    """
    info = {}
    if method == "analytic":
        A, Br, Brd = analytic_jacobian(vehicle)
    elif method == "exudyn":
        A, Br, Brd, info = exudyn_jacobian(vehicle)
    else:
        raise HisError(f"linearisation method '{method}' must be 'analytic' or 'exudyn'")
    ss = CoupledStateSpace(vehicle)
    C, outputs, output_units = output_matrix(vehicle)
    return LinearModel(A=A, Br=Br, Brd=Brd, C=C, states=list(ss.labels),
                       state_units=list(ss.units), outputs=outputs, output_units=output_units,
                       wheels=list(vehicle.wheels), x0=ss.equilibrium(),
                       scale=np.r_[np.ones(2 * vehicle.n_dof), vehicle.network.scale],
                       n_dof=vehicle.n_dof, method=method, vehicle=vehicle, info=info)
