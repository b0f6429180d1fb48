"""The coupled mechanical + fluid system as a plain first-order ODE (numpy).

``X = [q, qd, x_f]``: the template's generalised displacements and velocities, then the fluid
network's states.  This is the same set of equations the Exudyn model integrates, written
without Exudyn: it gives the analytic Jacobian for linearisation, the independent scipy
cross-check of the Exudyn simulation, and the baseline of the benchmarks.
"""

from __future__ import annotations

import numpy as np

from ..road import RoadInput
from ..vehicles.base import VehicleTemplate


class CoupledStateSpace:
    """``dX/dt = f(t, X)`` of a vehicle template with road inputs ``road`` (wheel -> RoadInput)."""

    def __init__(self, vehicle: VehicleTemplate, road: dict[str, RoadInput] | None = None):
        self.vehicle = vehicle
        self.net = vehicle.network
        self.n = vehicle.n_dof
        self.nf = self.net.n_states
        self.n_states = 2 * self.n + self.nf
        self.Minv = np.linalg.inv(vehicle.mass_matrix())
        self.road = road or {w: RoadInput() for w in vehicle.wheels}
        self.labels = (list(vehicle.dof_names) + [f"{d}_t" for d in vehicle.dof_names]
                       + list(self.net.labels))
        self.units = (list(vehicle.dof_units) + [f"{u}/s" for u in vehicle.dof_units]
                      + list(self.net.units))

    def equilibrium(self) -> np.ndarray:
        return np.r_[np.zeros(2 * self.n), self.net.equilibrium_state()]

    def road_at(self, t: float):
        r = np.array([self.road[w].value(t) for w in self.vehicle.wheels])
        rd = np.array([self.road[w].rate(t) for w in self.vehicle.wheels])
        return r, rd

    def split(self, X):
        n = self.n
        return X[:n], X[n:2 * n], X[2 * n:]

    def rhs(self, t: float, X: np.ndarray, r=None, rd=None) -> np.ndarray:
        q, qd, xf = self.split(X)
        if r is None:
            r, rd = self.road_at(t)
        F = self.net.strut_forces(xf)
        z, zd = self.vehicle.strut_kinematics(q, qd)
        qdd = self.Minv @ self.vehicle.applied_forces(q, qd, r, rd, F)
        return np.concatenate((qd, qdd, self.net.rhs(xf, z, zd)))

    def jacobian(self, t: float, X: np.ndarray, r=None, rd=None, with_input: bool = False):
        """df/dX (and, with ``with_input``, df/dr and df/drd) at time t and state X."""
        n = self.n
        q, qd, xf = self.split(X)
        if r is None:
            r, rd = self.road_at(t)
        F = self.net.strut_forces(xf)
        z, zd = self.vehicle.strut_kinematics(q, qd)
        Kq, Kqd, Kr, Krd, KF = self.vehicle.applied_forces_jacobian(q, qd, r, rd, F)
        Zq, Zdq, Zdqd = self.vehicle.strut_kinematics_jacobian(q, qd)
        Jf, Jz, Jzd = self.net.jacobian(xf, z, zd)
        A = np.zeros((self.n_states, self.n_states))
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n, :n] = self.Minv @ Kq
        A[n:2 * n, n:2 * n] = self.Minv @ Kqd
        A[n:2 * n, 2 * n:2 * n + self.net.n_nodes] = self.Minv @ KF @ self.net.G.T
        A[2 * n:, :n] = Jz @ Zq + Jzd @ Zdq
        A[2 * n:, n:2 * n] = Jzd @ Zdqd
        A[2 * n:, 2 * n:] = Jf
        if not with_input:
            return A
        Br = np.zeros((self.n_states, len(r)))
        Brd = np.zeros_like(Br)
        Br[n:2 * n] = self.Minv @ Kr
        Brd[n:2 * n] = self.Minv @ Krd
        return A, Br, Brd
