"""Nonlinear transient simulation with Exudyn's implicit solver, from static equilibrium.

Integrator (measured, see README "Solver choice"): Exudyn's generalized-alpha solver, which
integrates the fluid ODE1 states with the trapezoidal rule (A-stable, so the -3.5e4 1/s
valve-chamber poles do not limit the step), with system-wide numerical differentiation so
the Newton matrix contains the fluid/mechanical cross terms, and modified Newton (the
Jacobian is reused while it converges).  Explicit solvers are stability-limited here
(h |lambda| < ~3, i.e. h < 1e-4 s) and return "success" when they blow up.

The step is ``fine_step`` while a road input changes and for ``fine_window`` after it (the
bump excites pipe modes at 130 and 255 Hz), and ``step_size`` elsewhere; the solver keeps its
state across the change (one solver object, several ``SolveSteps`` calls).  Results are
checked after the run: a non-finite state, a pressure beyond ``simulation.pressure_limit``,
a strut beyond ``cylinder.travel_limit``, an emptied accumulator or a collapsed gas volume
stop with a :class:`SimulationError` naming time and location; cavitation (a pressure below
``fluid.vapour_pressure``) is a warning counted in the summary.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from .checks import check_response
from .errors import ParameterError, SimulationError
from .params import Params
from .response import Response
from .road import RoadInput, case_inputs


@dataclass
class Segment:
    t0: float
    t1: float
    step: float


def step_schedule(road: dict[str, RoadInput], t_end: float, step: float, fine_step: float,
                  fine_window: float) -> list[Segment]:
    """Piecewise-constant step sizes: fine while any input changes (+ fine_window), else coarse.

    Boundaries are rounded to multiples of the coarse step so outputs stay on a regular grid.
    """
    windows = []
    for r in road.values():
        for a, b in r.events:
            a, b = max(0.0, a), min(t_end, b + fine_window)
            if b > a:
                windows.append((math.floor(a / step) * step, math.ceil(b / step) * step))
    windows.sort()
    merged: list[list[float]] = []
    for a, b in windows:
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    segments, t = [], 0.0
    for a, b in merged:
        b = min(b, t_end)
        if a > t:
            segments.append(Segment(t, a, step))
        segments.append(Segment(max(a, t), b, fine_step))
        t = b
    if t < t_end - 1e-12:
        segments.append(Segment(t, t_end, step))
    return [s for s in segments if s.t1 - s.t0 > 1e-12]


def _check_road(road: dict, params: Params):
    limit = params["road"]["max_height"]
    for wheel, r in road.items():
        if not math.isfinite(r.amplitude):
            raise ParameterError(f"road input under the {wheel} tyre is not finite")
        if r.amplitude > limit:
            raise ParameterError(
                f"road input under the {wheel} tyre reaches {r.amplitude:g} m, beyond "
                f"road.max_height = {limit:g} m: the model (small roll, linear tyres, no "
                "wheel lift-off, strut end stops) is not valid there")


def simulate(params: Params, road: dict[str, RoadInput], t_end: float | None = None,
             vehicle=None, progress: bool | None = None, label: str = "") -> Response:
    """Simulate the template built from ``params`` (default HalfCarRollPlane) under ``road``.

    road: wheel name -> RoadInput; t_end [s] (default simulation.t_end); progress: print a
    progress line to stderr (None: only when the run takes longer than about a second).
    Returns a :class:`Response` with DOFs, DOF rates, road inputs, strut travels, all fluid
    states, accumulator gas volumes, and ``info`` (solver statistics, compute time, warnings).
    """
    import exudyn as exu
    from .exudyn_model import add_sensors
    from .vehicles import HalfCarRollPlane

    t_start_clock = time.perf_counter()
    sim = params["simulation"]
    t_end = float(sim["t_end"] if t_end is None else t_end)
    if not (math.isfinite(t_end) and t_end > 0):
        raise ParameterError(f"t_end = {t_end!r} s must be positive")
    if t_end > 3600:
        raise ParameterError(f"t_end = {t_end:g} s is more than an hour of simulated time")
    vehicle = vehicle or HalfCarRollPlane(params)
    missing = [w for w in vehicle.wheels if w not in road]
    if missing:
        raise ParameterError(f"no road input for wheel(s) {', '.join(missing)}")
    _check_road(road, params)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    handle = vehicle.build_exudyn(mbs, road)
    add_sensors(handle)
    mbs.Assemble()
    handle.finalize_indices()

    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.verboseMode = 0
    s.solution.file.write = False
    s.solution.sensors.writePeriod = sim["output_step"]
    s.show.computationTime = False
    s.show.statistics = False
    ti.newton.numericalDifferentiation.doSystemWideDifferentiation = True
    ti.newton.useModifiedNewton = True
    ti.generalizedAlpha.computeInitialAccelerations = True

    segments = step_schedule(road, t_end, sim["step_size"], sim["fine_step"], sim["fine_window"])
    # split long coarse segments into chunks so progress can be reported between them
    chunks: list[Segment] = []
    grid = sim["output_step"]  # chunk edges on the output grid keep the samples regular
    for seg in segments:
        n_chunks = max(1, int(math.ceil((seg.t1 - seg.t0) / 1.0)))
        edges = np.round(np.linspace(seg.t0, seg.t1, n_chunks + 1) / grid) * grid
        edges[0], edges[-1] = seg.t0, seg.t1
        chunks += [Segment(a, b, seg.step) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    first = chunks[0]
    ti.startTime, ti.endTime = 0.0, first.t1
    ti.numberOfSteps = max(1, int(round((first.t1 - first.t0) / first.step)))
    solver = exu.MainSolverImplicitSecondOrder()
    show = progress
    try:
        solver.InitializeSolver(mbs, s)
        for k, ch in enumerate(chunks):
            if k > 0:
                solver.it.endTime = ch.t1
                solver.it.currentStepSize = ch.step
                solver.it.minStepSize = min(solver.it.minStepSize, ch.step)
                solver.it.maxStepSize = max(ch.step, 1e-12)
            ok = solver.SolveSteps(mbs, s)
            if not ok:
                raise SimulationError(
                    f"{label or 'simulation'}: the implicit solver did not converge at "
                    f"t = {solver.it.currentTime:.6g} s (step {ch.step:g} s): the run diverged "
                    "or left the model's range")
            elapsed = time.perf_counter() - t_start_clock
            if show is None and elapsed > 1.0 and k < len(chunks) - 1:
                show = True
            if show:
                frac = ch.t1 / t_end
                bar = "#" * int(30 * frac)
                print(f"\r  simulating {label} [{bar:<30}] t = {ch.t1:6.3f} / {t_end:g} s "
                      f"({elapsed:5.1f} s)", end="", file=sys.stderr, flush=True)
        solver.FinalizeSolver(mbs, s)
    except exu.SolverError if hasattr(exu, "SolverError") else RuntimeError as exc:  # pragma: no cover
        raise SimulationError(f"{label or 'simulation'}: Exudyn solver failed: {exc}") from None
    finally:
        if show:
            print(file=sys.stderr)
    stats = {"newton_iterations": int(solver.it.newtonStepsCount),
             "jacobian_evaluations": int(solver.it.newtonJacobiCount),
             "steps": int(sum(round((c.t1 - c.t0) / c.step) for c in chunks)),
             "segments": [(c.t0, c.t1, c.step) for c in segments]}
    response = _collect(mbs, handle, vehicle, road, params)
    response.info.update(stats)
    response.info["compute_time_s"] = time.perf_counter() - t_start_clock
    check_response(response, vehicle, params, label)
    return response


def _collect(mbs, handle, vehicle, road, params) -> Response:
    net = vehicle.network
    fluid = mbs.GetSensorStoredData(handle.sensors["fluid"])
    t = fluid[:, 0].copy()
    # exact duplicates can appear at chunk boundaries: keep the first of each time
    keep = np.r_[True, np.diff(t) > 1e-12]
    t, fluid = t[keep], fluid[keep]
    X = handle.x0 + handle.scale * fluid[:, 1:]
    q = np.zeros((len(t), vehicle.n_dof))
    qd = np.zeros_like(q)
    for i, (node, k) in enumerate(handle.dof_coords):
        u = mbs.GetSensorStoredData(handle.sensors[("u", node)])[keep]
        v = mbs.GetSensorStoredData(handle.sensors[("v", node)])[keep]
        q[:, i] = handle.dof_sign[i] * u[:, 1 + k]
        qd[:, i] = handle.dof_sign[i] * v[:, 1 + k]
    ch, units = {}, {}
    for i, (name, unit) in enumerate(zip(vehicle.dof_names, vehicle.dof_units)):
        ch[name], units[name] = q[:, i], unit
    for i, (name, unit) in enumerate(zip(vehicle.dof_names, vehicle.dof_units)):
        ch[name + "_t"], units[name + "_t"] = qd[:, i], unit + "/s"
    for w in vehicle.wheels:
        ch[f"r_{w}"] = np.array([road[w].value(ti) for ti in t])
        units[f"r_{w}"] = "m"
    Z = np.array([vehicle.strut_kinematics(q[k], qd[k])[0] for k in range(len(t))])
    for j, s in enumerate(vehicle.struts):
        ch[f"z_{s}"], units[f"z_{s}"] = Z[:, j], "m"
    for j, label in enumerate(net.labels):
        ch[label], units[label] = X[:, j], net.units[j]
    if len(net.acc_idx):
        Vg = net.gas_volume(X[:, net.acc_idx])
        for k, (i, acc) in enumerate(net.accumulators):
            name = "V_gas_" + net.nodes[i].label[2:]
            ch[name], units[name] = Vg[:, k], "m^3"
    return Response(t, ch, units, {"states": X, "q": q, "qd": qd, "z": Z})


def simulate_case(case: str, height: float = 0.05, t_end: float | None = None,
                  params: Params | None = None, progress: bool | None = None) -> Response:
    """The paper's cases: "bounce" (+h under both tyres) or "roll" (+h left, -h right), or
    "none" (no input: the model must stay at rest)."""
    from . import params as P
    params = params or P.default()
    if not (isinstance(height, (int, float)) and math.isfinite(height)):
        raise ParameterError(f"--height = {height!r} m must be a finite number")
    road = case_inputs(case, float(height), params["road"]["rise_time"])
    resp = simulate(params, road, t_end, progress=progress, label=f"{case} {height:g} m")
    resp.info.update({"case": case, "height": float(height)})
    return resp
