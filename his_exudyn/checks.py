"""Run-time checks of a simulated response: the solver's own "success" is not trusted.

A non-finite state, a pressure beyond ``simulation.pressure_limit``, a strut beyond
``cylinder.travel_limit``, an emptied accumulator or a collapsed gas volume raise a
:class:`SimulationError` naming time and location; cavitation (a pressure below
``fluid.vapour_pressure``) is a warning counted in ``response.info``.
"""

from __future__ import annotations

import numpy as np

from .errors import SimulationError
from .params import Params
from .response import Response


def check_response(resp: Response, vehicle, params: Params, label: str = "") -> None:
    """Stop on a run that left the model's validity; count cavitation as a warning."""
    net = vehicle.network
    X, Z, t = resp.info["states"], resp.info["z"], resp.t
    who = label or "simulation"

    def first(mask2d):
        k = int(np.argmax(mask2d.any(axis=1)))
        return k, int(np.argmax(mask2d[k]))

    bad = ~np.isfinite(X)
    if bad.any() or not np.all(np.isfinite(resp.info["q"])):
        k = int(np.argmax(bad.any(axis=1) | ~np.isfinite(resp.info["q"]).all(axis=1)))
        raise SimulationError(f"{who}: the state became non-finite at t = {t[k]:.6g} s (diverged)")
    P = X[:, :net.n_nodes]
    plim = params["simulation"]["pressure_limit"]
    over = np.abs(P) > plim
    if over.any():
        k, i = first(over)
        raise SimulationError(
            f"{who}: pressure {P[k, i]:.4g} Pa at {net.nodes[i].label[2:]} at t = {t[k]:.6g} s is beyond "
            f"simulation.pressure_limit = {plim:g} Pa (diverged)")
    travel = params["cylinder"]["travel_limit"]
    out = np.abs(Z) > travel
    if out.any():
        k, j = first(out)
        raise SimulationError(
            f"{who}: strut {vehicle.struts[j]} travel {Z[k, j]:.4g} m at t = {t[k]:.6g} s is beyond "
            f"cylinder.travel_limit = {travel:g} m")
    if len(net.acc_idx):
        Pa = P[:, net.acc_idx]
        empty = Pa < net.acc_p0
        if empty.any():
            k, a = first(empty)
            raise SimulationError(
                f"{who}: accumulator {net.nodes[net.acc_idx[a]].label[2:]} emptied at t = {t[k]:.6g} s: "
                f"pressure {Pa[k, a]:.4g} Pa below its precharge {net.acc_p0[a]:g} Pa")
        frac = params["accumulator"]["min_gas_fraction"]
        Vg = net.gas_volume(Pa)
        small = Vg < frac * net.acc_V0
        if small.any():
            k, a = first(small)
            raise SimulationError(
                f"{who}: accumulator {net.nodes[net.acc_idx[a]].label[2:]} gas volume {Vg[k, a] * 1e6:.3g} ml "
                f"at t = {t[k]:.6g} s is below accumulator.min_gas_fraction = {frac:g} of the "
                f"precharge volume (gas collapsed)")
    pv = params["fluid"]["vapour_pressure"]
    cav = P < pv
    warnings = []
    if cav.any():
        k, i = first(cav)
        n_samples = int(cav.any(axis=1).sum())
        nodes = sorted({net.nodes[j].label[2:] for j in np.flatnonzero(cav.any(axis=0))})
        warnings.append(
            f"cavitation: pressure below fluid.vapour_pressure = {pv:g} Pa in {n_samples} samples "
            f"at {', '.join(nodes)}; first at {net.nodes[i].label[2:]} t = {t[k]:.6g} s "
            f"({P[k, i]:.4g} Pa); the model keeps the oil liquid there")
    resp.info["cavitation_samples"] = int(cav.any(axis=1).sum())
    resp.info["warnings"] = warnings
