"""Run-time checks of a simulated response: the solver's own "success" is not trusted.

A non-finite state, a pressure beyond ``simulation.pressure_limit``, a strut beyond
``cylinder.travel_limit``, an emptied (bottomed) accumulator or a collapsed gas volume raise
a :class:`SimulationError` whose one-line message names the time, the place (node, strut,
accumulator or coordinate) and the limit; cavitation (an absolute pressure below
``fluid.vapour_pressure``, or below zero) is a warning counted in ``response.info``.

:func:`check_response` checks the recorded samples after a run.  :class:`RunMonitor` applies
the same limits to the state at every solver step (an Exudyn pre-step user function), so that
a run stops at the step where it leaves the model's validity instead of at its end.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import SimulationError
from .params import Params
from .response import Response


def _place(label: str) -> str:
    """A fluid state label without its prefix: ``p_A.junction`` -> ``A.junction``."""
    return label[2:] if label[:2] in ("p_", "Q_") else label


class Limits:
    """The limits of a parameter set, as pressures and travels that are cheap to compare.

    The gas-collapse limit (gas volume below ``min_gas_fraction`` of the precharge volume) is
    turned into the accumulator pressure at which it happens, so that each check is one
    comparison per accumulator.
    """

    def __init__(self, vehicle, params: Params):
        net = vehicle.network
        self.net, self.vehicle = net, vehicle
        self.p_max = float(params["simulation"]["pressure_limit"])
        self.travel = float(params["cylinder"]["travel_limit"])
        self.p_vapour = float(params["fluid"]["vapour_pressure"])
        self.frac = float(params["accumulator"]["min_gas_fraction"])
        self.acc_idx = np.asarray(net.acc_idx, int)
        self.acc_p0 = np.asarray(net.acc_p0, float)
        if len(self.acc_idx):
            n, pm, Vm = net.acc_n, net.mean_pressure, net.acc_Vm
            V_min = self.frac * net.acc_V0
            poly = pm * (Vm / np.maximum(V_min, 1e-300)) ** n
            lin = pm * (1.0 + n * (1.0 - V_min / Vm))
            self.acc_p_collapse = np.where(net.acc_linear, lin, poly)
        else:
            self.acc_p_collapse = np.zeros(0)
        self.acc_checks = list(zip(self.acc_idx.tolist(), self.acc_p0.tolist(),
                                   self.acc_p_collapse.tolist()))
        self.state_labels = list(net.labels)
        self.dof_names = list(vehicle.dof_names)

    # ---------------------------------------------------------------- the checks
    def first_problem(self, t, X, q, qd, Z, who: str) -> str | None:
        """The first problem (earliest sample) in a record, as one line, or None.

        t [s] (n,); X fluid states, SI (n, n_states); q, qd DOFs and rates (n, n_dof);
        Z strut compressions [m] (n, n_struts).
        """
        net = self.net
        t = np.atleast_1d(t)
        X, q, qd, Z = (np.atleast_2d(a) for a in (X, q, qd, Z))
        candidates = []   # (sample index, message); the earliest wins

        bad = ~np.isfinite(X)
        bad_q, bad_qd = ~np.isfinite(q), ~np.isfinite(qd)
        rows = bad.any(axis=1) | bad_q.any(axis=1) | bad_qd.any(axis=1)
        if rows.any():
            k = int(np.argmax(rows))
            if bad[k].any():
                where = _place(self.state_labels[int(np.argmax(bad[k]))])
            elif bad_q[k].any():
                where = self.dof_names[int(np.argmax(bad_q[k]))]
            else:
                where = self.dof_names[int(np.argmax(bad_qd[k]))] + " rate"
            candidates.append((k, f"{who}: the state became non-finite at {where} at t = "
                                  f"{t[k]:.6g} s (diverged)"))
            X, Z = X[:k], Z[:k]   # the other checks only look before it
        P = X[:, :net.n_nodes]
        over = np.abs(P) > self.p_max
        if over.any():
            k, i = _first(over)
            candidates.append((k, (
                f"{who}: pressure {P[k, i]:.4g} Pa at {_place(net.labels[i])} at t = {t[k]:.6g} s "
                f"is beyond simulation.pressure_limit = {self.p_max:g} Pa (diverged)")))
        out = np.abs(Z) > self.travel
        if out.any():
            k, j = _first(out)
            candidates.append((k, (
                f"{who}: strut {self.vehicle.struts[j]} travel {Z[k, j]:.4g} m at t = {t[k]:.6g} s "
                f"is beyond cylinder.travel_limit = {self.travel:g} m")))
        if len(self.acc_idx):
            Pa = P[:, self.acc_idx]
            empty = Pa < self.acc_p0
            if empty.any():
                k, a = _first(empty)
                candidates.append((k, (
                    f"{who}: accumulator {_place(net.labels[self.acc_idx[a]])} bottomed (no oil "
                    f"left) at t = {t[k]:.6g} s: pressure {Pa[k, a]:.4g} Pa below its precharge "
                    f"{self.acc_p0[a]:g} Pa")))
            small = Pa > self.acc_p_collapse
            if small.any():
                k, a = _first(small)
                Vg = float(net.gas_volume(Pa[k])[a])
                candidates.append((k, (
                    f"{who}: accumulator {_place(net.labels[self.acc_idx[a]])} gas volume "
                    f"{Vg * 1e6:.3g} ml at t = {t[k]:.6g} s (pressure {Pa[k, a]:.4g} Pa) is below "
                    f"accumulator.min_gas_fraction = {self.frac:g} of the precharge volume "
                    "(gas collapsed)")))
        if not candidates:
            return None
        return min(candidates, key=lambda c: c[0])[1]

    def cavitation(self, t, X) -> tuple[int, list[str]]:
        """(number of samples with any node below the vapour pressure, warning lines)."""
        net = self.net
        P = np.atleast_2d(X)[:, :net.n_nodes]
        cav = P < self.p_vapour
        if not cav.any():
            return 0, []
        k, i = _first(cav)
        n_samples = int(cav.any(axis=1).sum())
        n_negative = int((P < 0.0).any(axis=1).sum())
        nodes = sorted({_place(net.labels[j]) for j in np.flatnonzero(cav.any(axis=0))})
        neg = (f", {n_negative} of them below 0 Pa absolute" if n_negative and self.p_vapour > 0
               else "")
        return n_samples, [
            f"cavitation: pressure below fluid.vapour_pressure = {self.p_vapour:g} Pa in "
            f"{n_samples} samples{neg} at {', '.join(nodes)}; first at {_place(net.labels[i])} "
            f"t = {t[k]:.6g} s ({P[k, i]:.4g} Pa); the model keeps the oil liquid there"]


def _first(mask2d) -> tuple[int, int]:
    """(row, column) of the first True of the earliest row that has one."""
    k = int(np.argmax(mask2d.any(axis=1)))
    return k, int(np.argmax(mask2d[k]))


def check_response(resp: Response, vehicle, params: Params, label: str = "") -> None:
    """Stop on a run that left the model's validity; count cavitation as a warning.

    Raises :class:`SimulationError` (one line: time, place, limit) for the earliest problem in
    the recorded samples; sets ``resp.info["cavitation_samples"]`` and ``resp.info["warnings"]``.
    """
    limits = Limits(vehicle, params)
    info = resp.info
    problem = limits.first_problem(resp.t, info["states"], info["q"], info["qd"], info["z"],
                                   label or "simulation")
    if problem:
        raise SimulationError(problem)
    n, warnings = limits.cavitation(resp.t, info["states"])
    info["cavitation_samples"] = n
    info["warnings"] = warnings


class RunMonitor:
    """The checks of :func:`check_response` on the state at every solver step.

    Usage in a simulation loop (one comparison per limit, ~10 us a checked step)::

        monitor = RunMonitor(vehicle, params, label)
        mbs.SetPreStepUserFunction(monitor.prestep_function(handle))
        ok = solver.SolveSteps(mbs, settings)
        monitor.raise_if_stopped()     # before trusting ``ok``

    The pre-step function returns False (Exudyn then ends the time integration) at the first
    step whose starting state fails a check, and keeps the message for
    :meth:`raise_if_stopped`.  Cavitation is not checked per step (it is a warning counted on
    the recorded samples).
    """

    def __init__(self, vehicle, params: Params, label: str = ""):
        self.limits = Limits(vehicle, params)
        self.vehicle = vehicle
        self.who = label or "simulation"
        self.problem: str | None = None

    def check(self, t: float, x, q, qd) -> bool:
        """Check one state (t [s], fluid state x in SI, DOFs q and rates qd); False if it fails."""
        L = self.limits
        x, q, qd = np.asarray(x, float), np.asarray(q, float), np.asarray(qd, float)
        z = self.vehicle.strut_kinematics(q, qd)[0]
        # fast path (the usual case) on Python floats, ~5 us: a sum is finite only if every
        # term is; the full check below only words the problem
        p = x[:L.net.n_nodes].tolist()
        zs = z.tolist()
        if (math.isfinite(sum(x.tolist()) + sum(q.tolist()) + sum(qd.tolist()))
                and max(p) <= L.p_max and min(p) >= -L.p_max
                and max(zs) <= L.travel and min(zs) >= -L.travel):
            ok = True
            for i, p0, pc in L.acc_checks:
                if not p0 <= p[i] <= pc:
                    ok = False
            if ok:
                return True
        problem = L.first_problem(t, x, q, qd, z, self.who)
        if problem and self.problem is None:
            self.problem = problem
        return problem is None

    def prestep_function(self, handle, every: int = 1):
        """An Exudyn ``PreStepUserFunction(mbs, t) -> bool`` reading the state through ``handle``
        (an :class:`~his_exudyn.exudyn_model.ExudynVehicle`), checking every ``every``-th step.

        Cost: about 10 us per checked step (reading the state is half of it; measured 0.17 s
        -> 0.21 s for 4000 steps of the half-car).
        """
        import exudyn as exu
        coords = exu.OutputVariableType.Coordinates
        count = [0]

        def prestep(mbs, t):
            count[0] += 1
            if count[0] % every:
                return True
            q, qd = handle.dof_state()
            z, _ = handle.template.strut_kinematics(q, qd)
            x = handle.fluid_state(mbs.GetNodeOutput(handle.ode1_node, coords), z)
            return self.check(t, x, q, qd)

        return prestep

    def raise_if_stopped(self) -> None:
        """Raise the :class:`SimulationError` of the first failed check, if any."""
        if self.problem:
            raise SimulationError(self.problem)
