"""Assembly of circuit netlists into one vector of first-order (ODE1) states.

State ``x = [p (node pressures, Pa), Q (pipe element flows, m^3/s)]``.  Inputs are the strut
compressions ``z`` [m] and their rates ``zdot`` [m/s] (wheel up relative to body).  Outputs are
the strut forces on the body ``F = G^T (p - p_ambient)`` [N] (the wheels get ``-F``).

Equations (see :mod:`.elements` for each law):

* node i:   ``C_i(p, z) dp_i/dt = sum of branch flows into i + src_i`` with
  ``src = G zdot`` (times ``1 + g(p)`` on chambers with volume coupling),
* pipe element e: ``I_e dQ_e/dt = p_a - p_b - R_e Q_e``,
* valve v (algebraic): ``Q_v = q(p_a - p_b)``.

Everything is vectorised over nodes and branches; :meth:`FluidNetwork.jacobian` is the exact
derivative of :meth:`FluidNetwork.rhs`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ParameterError
from .circuit import Circuit
from .elements import Accumulator, Chamber, DamperValve, Junction
from .fluid import Fluid


@dataclass
class NodeInfo:
    label: str       # state label, e.g. "p_A.junction"
    circuit: str
    name: str        # netlist node name, or "<pipe>.<k>" for internal pipe nodes
    kind: str        # junction | chamber | accumulator | pipe


class FluidNetwork:
    """All circuits of a vehicle assembled into one ODE1 system.

    circuits: the netlists; struts: strut names in input order; fluid: oil properties;
    mean_pressure [Pa]: static pressure of every circuit; ambient_pressure [Pa]: acts on the
    rod area outside the cylinder.
    """

    def __init__(self, circuits: Sequence[Circuit], struts: Sequence[str], fluid: Fluid,
                 mean_pressure: float, ambient_pressure: float = 0.0):
        self.circuits = list(circuits)
        self.struts = list(struts)
        self.fluid = fluid
        self.mean_pressure = float(mean_pressure)
        self.ambient_pressure = float(ambient_pressure)
        self._assemble()

    # ------------------------------------------------------------ assembly
    def _assemble(self):
        nodes: list[NodeInfo] = []
        V0: list[float] = []          # oil volume per node [m^3]
        index: dict[tuple[str, str], int] = {}
        chambers: list[tuple[int, Chamber]] = []
        accs: list[tuple[int, Accumulator]] = []
        valves: list[tuple[int, int, DamperValve]] = []
        elems: list[tuple[int, int, float, float, str]] = []  # a, b, inertance, resistance, label
        rho, mu = self.fluid.density, self.fluid.viscosity
        seen_circuits = set()
        for c in self.circuits:
            if c.name in seen_circuits:
                raise ParameterError(f"circuit name '{c.name}' is used twice")
            seen_circuits.add(c.name)
            c.check()
            for node in c.nodes.values():
                i = len(nodes)
                index[(c.name, node.name)] = i
                kind = {Junction: "junction", Chamber: "chamber", Accumulator: "accumulator"}[type(node)]
                nodes.append(NodeInfo(f"p_{c.name}.{node.name}", c.name, node.name, kind))
                if isinstance(node, Chamber):
                    if node.strut not in self.struts:
                        raise ParameterError(
                            f"circuit {c.name}: chamber {node.name} is on unknown strut '{node.strut}' "
                            f"(struts: {', '.join(self.struts)})")
                    V0.append(node.dead_volume)
                    chambers.append((i, node))
                elif isinstance(node, Accumulator):
                    V0.append(node.volume)
                    accs.append((i, node))
                else:
                    V0.append(node.volume)
            for b in c.branches:
                ia, ib = index[(c.name, b.a)], index[(c.name, b.b)]
                if isinstance(b, DamperValve):
                    valves.append((ia, ib, b))
                    continue
                n, le = b.elements, b.length / b.elements
                ve = b.area * le
                chain = [ia]
                for k in range(1, n):
                    index[(c.name, f"{b.name}.{k}")] = len(nodes)
                    chain.append(len(nodes))
                    nodes.append(NodeInfo(f"p_{c.name}.{b.name}.{k}", c.name, f"{b.name}.{k}", "pipe"))
                    V0.append(0.0)
                chain.append(ib)
                for k in range(n):
                    V0[chain[k]] += ve / 2
                    V0[chain[k + 1]] += ve / 2
                    label = f"Q_{c.name}.{b.name}" + (f".{k + 1}" if n > 1 else "")
                    elems.append((chain[k], chain[k + 1], rho * le / b.area,
                                  8 * np.pi * mu * le / b.area ** 2, label))
        self.nodes = nodes
        self.node_index = index
        nn, nv, ne, ns = len(nodes), len(valves), len(elems), len(self.struts)
        self.n_nodes, self.n_valves, self.n_elements = nn, nv, ne
        self.n_states = nn + ne
        self.V0 = np.array(V0)
        # strut coupling: G[i, j] = -dV_i/dz_j
        self.G = np.zeros((nn, ns))
        self.coupled = np.zeros(nn, bool)
        self.chambers = chambers
        for i, ch in chambers:
            self.G[i, self.struts.index(ch.strut)] += ch.displacement_per_stroke
            self.coupled[i] = ch.volume_coupling
        self.any_coupled = bool(self.coupled.any())
        for j, s in enumerate(self.struts):  # single-acting struts (one chamber) are allowed
            if not np.any(self.G[:, j]):
                raise ParameterError(f"strut '{s}' has no chamber in any circuit")
        # accumulators
        self.accumulators = accs
        self.acc_idx = np.array([i for i, _ in accs], int)
        self.acc_n = np.array([a.gas_index for _, a in accs])
        self.acc_Vm = np.array([a.gas_volume_at(self.mean_pressure) for _, a in accs])
        self.acc_p0 = np.array([a.precharge_pressure for _, a in accs])
        self.acc_V0 = np.array([a.precharge_volume for _, a in accs])
        self.acc_linear = np.array([a.law == "linear" for _, a in accs], bool)
        # valves
        self.valves = [v for _, _, v in valves]
        self.Ev = np.zeros((nv, nn))
        for k, (ia, ib, _) in enumerate(valves):
            self.Ev[k, ia], self.Ev[k, ib] = 1.0, -1.0
        self.EvT = self.Ev.T.copy()
        self.vR = np.array([v.resistance for v in self.valves])
        self.vK = np.array([v.quadratic for v in self.valves])
        self.valves_linear = not np.any(self.vK)
        # pipe elements
        self.Ee = np.zeros((ne, nn))
        for k, (ia, ib, _, _, _) in enumerate(elems):
            self.Ee[k, ia], self.Ee[k, ib] = 1.0, -1.0
        self.EeT = self.Ee.T.copy()
        self.eI = np.array([e[2] for e in elems])
        self.eR = np.array([e[3] for e in elems])
        self.element_labels = [e[4] for e in elems]
        # every node needs compliance, else its pressure is not a state
        C = self.compliance(np.full(nn, self.mean_pressure), np.zeros(ns))
        bad = [nodes[i].label for i in range(nn) if not C[i] > 0]
        if bad:
            raise ParameterError(f"node(s) {', '.join(bad)} have no oil or gas volume: give them a "
                                 "volume or merge them into a neighbour")
        self.labels = [n.label for n in nodes] + self.element_labels
        self.units = ["Pa"] * nn + ["m^3/s"] * ne
        self.circuit_of_node = np.array([[c.name for c in self.circuits].index(n.circuit) for n in nodes])
        # scale for solvers: pressures in MPa, flows in l/s
        self.scale = np.r_[np.full(nn, 1e6), np.full(ne, 1e-3)]

    # ------------------------------------------------------------ laws
    def equilibrium_state(self) -> np.ndarray:
        """Static state: every node at the mean pressure, no flow."""
        return np.r_[np.full(self.n_nodes, self.mean_pressure), np.zeros(self.n_elements)]

    def gas_volume(self, p_acc: np.ndarray) -> np.ndarray:
        """Accumulator gas volumes [m^3] at accumulator pressures p_acc [Pa]."""
        p = np.maximum(p_acc, 1e-3 * self.mean_pressure)
        V = self.acc_Vm * (self.mean_pressure / p) ** (1.0 / self.acc_n)
        if self.acc_linear.any():
            lin = self.acc_Vm * (1.0 - (p_acc - self.mean_pressure) / (self.acc_n * self.mean_pressure))
            V = np.where(self.acc_linear, lin, V)
        return V

    def _gas_compliance(self, pa):
        """dV_gas/dp (sign reversed) [m^3/Pa] and its pressure derivative."""
        n, pm = self.acc_n, self.mean_pressure
        V = self.gas_volume(pa)
        C = V / (n * pa)
        Cp = -(1.0 + 1.0 / n) * V / (n * pa ** 2)
        if self.acc_linear.any():
            C = np.where(self.acc_linear, self.acc_Vm / (n * pm), C)
            Cp = np.where(self.acc_linear, 0.0, Cp)
        return C, Cp

    def oil_volume(self, z: np.ndarray) -> np.ndarray:
        """Oil volume per node [m^3] for compliance (dead volumes unless volume coupling)."""
        if not self.any_coupled:
            return self.V0
        return self.V0 - self.coupled * (self.G @ z)

    def compliance(self, p: np.ndarray, z: np.ndarray) -> np.ndarray:
        """C = dm/dp [m^3/Pa] per node."""
        C = self.oil_volume(z) / self.fluid.beta(p)
        if len(self.acc_idx):
            C[self.acc_idx] += self._gas_compliance(p[self.acc_idx])[0]
        return C

    def valve_flow(self, dp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Valve flows Q [m^3/s] for pressure drops dp [Pa], and dQ/ddp."""
        if self.valves_linear:
            return dp / self.vR, 1.0 / self.vR
        root = np.sqrt(self.vR ** 2 + 4.0 * self.vK * np.abs(dp))
        return 2.0 * dp / (self.vR + root), 1.0 / root

    def strut_forces(self, x: np.ndarray) -> np.ndarray:
        """Strut forces on the body [N] (upward positive); the wheels get the opposite."""
        return self.G.T @ (x[:self.n_nodes] - self.ambient_pressure)

    def rhs(self, x: np.ndarray, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
        """dx/dt for state x, strut compressions z [m] and rates zdot [m/s]."""
        nn = self.n_nodes
        p, Q = x[:nn], x[nn:]
        Qv, _ = self.valve_flow(self.Ev @ p)
        net = self.G @ zdot
        if self.any_coupled:
            net = net * np.where(self.coupled, 1.0 + self.fluid.strain(p), 1.0)
        net -= self.EvT @ Qv + self.EeT @ Q
        return np.concatenate((net / self.compliance(p, z), (self.Ee @ p - self.eR * Q) / self.eI))

    def jacobian(self, x: np.ndarray, z: np.ndarray, zdot: np.ndarray):
        """Exact derivatives of :meth:`rhs`: returns (df/dx, df/dz, df/dzdot)."""
        nn, ne = self.n_nodes, self.n_elements
        p, Q = x[:nn], x[nn:]
        beta = self.fluid.beta(p)
        Qv, dQv = self.valve_flow(self.Ev @ p)
        fac = np.where(self.coupled, 1.0 + self.fluid.strain(p), 1.0) if self.any_coupled else 1.0
        src = (self.G @ zdot) * fac
        net = src - self.EvT @ Qv - self.EeT @ Q
        C = self.compliance(p, z)
        pdot = net / C
        # dC/dp: oil part -V beta'/beta^2, gas part d/dp [V(p)/(n p)] = -(1 + 1/n) V/(n p^2)
        Vo = self.oil_volume(z)
        Cp = -Vo * self.fluid.dbeta_dp(p) / beta ** 2
        if len(self.acc_idx):
            Cp[self.acc_idx] += self._gas_compliance(p[self.acc_idx])[1]
        J = np.zeros((nn + ne, nn + ne))
        Jpp = -(self.EvT * dQv) @ self.Ev
        if self.any_coupled:
            Jpp += np.diag(np.where(self.coupled, (self.G @ zdot) / beta, 0.0))
        J[:nn, :nn] = Jpp / C[:, None] - np.diag(pdot * Cp / C)
        J[:nn, nn:] = -self.EeT / C[:, None]
        J[nn:, :nn] = self.Ee / self.eI[:, None]
        J[nn:, nn:] = np.diag(-self.eR / self.eI)
        Jzdot = np.zeros((nn + ne, len(self.struts)))
        Jzdot[:nn] = self.G * (fac / C if self.any_coupled else 1.0 / C)[:, None]
        Jz = np.zeros_like(Jzdot)
        if self.any_coupled:
            Jz[:nn] = (self.coupled * pdot / (beta * C))[:, None] * self.G
        return J, Jz, Jzdot

    # ------------------------------------------------------------ invariants
    def stored_oil(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Oil stored per circuit [m^3 at the reference pressure], conserved in a closed circuit.

        m_i = V0_i (1 + g(p_i)) - (G z)_i * (1 + g(p_i) if volume coupling else 1) - V_gas,i(p_i).
        """
        p = x[:self.n_nodes]
        g = self.fluid.strain(p)
        Gz = self.G @ z
        m = self.V0 * (1.0 + g) - Gz * np.where(self.coupled, 1.0 + g, 1.0)
        if len(self.acc_idx):
            m[self.acc_idx] -= self.gas_volume(p[self.acc_idx])
        return np.bincount(self.circuit_of_node, weights=m, minlength=len(self.circuits))

    def dissipated_power(self, x: np.ndarray) -> np.ndarray:
        """Hydraulic power turned into heat [W] per valve and per pipe element (each >= 0)."""
        p, Q = x[:self.n_nodes], x[self.n_nodes:]
        dp = self.Ev @ p
        Qv, _ = self.valve_flow(dp)
        return np.r_[dp * Qv, self.eR * Q ** 2]

    @property
    def dissipator_labels(self) -> list[str]:
        return [f"valve {v.name}" for v in self.valves] + [f"pipe {l[2:]}" for l in self.element_labels]

