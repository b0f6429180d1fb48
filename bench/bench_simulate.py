"""Benchmark: a 2 s roll-bump simulation through Exudyn against scipy ``solve_ivp`` runs of the
same equations (his_exudyn.analysis.statespace, vectorised, exact Jacobian), all timed in this
run on this machine.  Prints times, ratios (baseline / ours: > 1 means we are faster) and the
accuracy of each run against a tight-tolerance reference.

    python bench/bench_simulate.py [--repeat N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from his_exudyn import params as P
from his_exudyn.analysis.statespace import CoupledStateSpace
from his_exudyn.road import case_inputs
from his_exudyn.simulate import simulate
from his_exudyn.vehicles import HalfCarRollPlane

T_END, H = 2.0, 0.05


def ours(params):
    t0 = time.perf_counter()
    road = case_inputs("roll", H, params["road"]["rise_time"])
    resp = simulate(params, road, T_END, progress=False)
    return time.perf_counter() - t0, resp.t, resp["theta"], resp["y_wl"]


def scipy_run(params, method, rtol, atol_scale, t_eval, fine_max_step=1.25e-3):
    """Model assembly + solve, in two legs so the small maximum step covers only the ramp."""
    t0 = time.perf_counter()
    road = case_inputs("roll", H, params["road"]["rise_time"])
    ss = CoupledStateSpace(HalfCarRollPlane(params), road)
    atol = np.r_[np.full(2 * ss.n, 1e-9), ss.net.scale * 1e-9] * atol_scale
    t_ramp = 0.01
    kw = dict(method=method, rtol=rtol, atol=atol, jac=ss.jacobian)
    a = solve_ivp(ss.rhs, (0, t_ramp), ss.equilibrium(), max_step=fine_max_step,
                  t_eval=t_eval[t_eval <= t_ramp], **kw)
    b = solve_ivp(ss.rhs, (t_ramp, T_END), a.y[:, -1], t_eval=t_eval[t_eval > t_ramp], **kw)
    y = np.hstack([a.y, b.y])
    return time.perf_counter() - t0, np.r_[a.t, b.t], y[3], y[0], a.nfev + b.nfev


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="best of N runs (default 3)")
    args = ap.parse_args()
    params = P.default()
    t_eval = np.arange(0.0, T_END + 1e-12, params["simulation"]["output_step"])
    # tight reference
    _, tr, th_ref, yw_ref, _ = scipy_run(params, "Radau", 1e-10, 1e-3, t_eval, 2.5e-4)
    rows = []
    best = min((ours(params) for _ in range(args.repeat)), key=lambda r: r[0])
    rows.append(("his-exudyn (Exudyn implicit)", best[0], best[2], best[3], ""))
    for method in ("Radau", "BDF", "LSODA"):
        r = min((scipy_run(params, method, 1e-6, 1.0, t_eval) for _ in range(args.repeat)),
                key=lambda r: r[0])
        rows.append((f"scipy {method}, exact Jacobian", r[0], r[2], r[3], f"{r[4]} rhs calls"))
    base = rows[0][1]
    print(f"2 s roll bump (h = {H} m), default parameters, best of {args.repeat}")
    print(f"{'run':34s} {'time [s]':>9s} {'ratio':>7s} {'roll err':>9s} {'wheel err':>9s}")
    for name, t, th, yw, note in rows:
        e_th = np.abs(th - th_ref).max() / np.abs(th_ref).max()
        e_yw = np.abs(yw - yw_ref).max() / np.abs(yw_ref).max()
        print(f"{name:34s} {t:9.3f} {t / base:7.2f} {100 * e_th:8.1e}% {100 * e_yw:8.1e}%  {note}")
    print("ratio = run time / his-exudyn time (> 1: his-exudyn is faster); errors: max deviation "
          "from a Radau rtol=1e-10 reference, relative to the peak")


if __name__ == "__main__":
    main()
