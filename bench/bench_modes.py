"""Benchmark: the free-vibration analysis (``compute_modes``, ``his-exudyn modes``) after import,
against a plain ``numpy.linalg.eig`` of the same scaled state matrix timed in this run.

Prints best-of-N wall times and the ratio ours / baseline (how many bare eigen-decompositions
the complete analysis costs: assembly, linearisation, deflation of the conserved oil,
classification, shapes), plus the other pieces of issue 3 for scale: the Exudyn-difference
Jacobian, sensitivities to every parameter, an 800-point FRF, and the whole command.

    python bench/bench_modes.py [--repeat N]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import time

import numpy as np

from his_exudyn import cli
from his_exudyn import params as P
from his_exudyn.analysis.frf import frf
from his_exudyn.analysis.linearize import linearize
from his_exudyn.analysis.modes import compute_modes
from his_exudyn.analysis.sensitivity import sensitivities
from his_exudyn.vehicles import HalfCarRollPlane


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20, help="best of N runs (default 20)")
    args = ap.parse_args()
    n = max(1, args.repeat)
    rows = []
    for elements in (1, 8):
        params = P.load(overrides={"pipes.elements_per_pipe": elements})
        As = linearize(HalfCarRollPlane(params)).scaled()[0]
        t_eig = best(lambda: np.linalg.eig(As), n)
        t_ours = best(lambda: compute_modes(params), n)
        rows.append((f"compute_modes, {As.shape[0]} states", t_ours, t_eig))
    params = P.load()
    vehicle = HalfCarRollPlane(params)
    As = linearize(vehicle).scaled()[0]
    t_eig = best(lambda: np.linalg.eig(As), n)
    rows.append(("linearize via Exudyn differences", best(lambda: linearize(vehicle, "exudyn"),
                                                           max(1, n // 4)), t_eig))
    result = compute_modes(params)
    rows.append(("sensitivities (every scalar parameter)",
                 best(lambda: sensitivities(params, result=result), max(1, n // 4)), t_eig))
    rows.append(("FRF, 800 frequencies", best(lambda: frf(result.linear_model), n), t_eig))

    def command():
        with contextlib.redirect_stdout(io.StringIO()):
            assert cli.main(["modes"]) == 0

    command()   # first call imports the command modules
    rows.append(("his-exudyn modes (in process, after import)", best(command, n), t_eig))

    print(f"baseline: numpy.linalg.eig of the same scaled state matrix, best of {n}")
    print(f"{'task':<46} {'time [ms]':>10} {'eig [ms]':>9} {'ratio':>8}")
    for name, t, t0 in rows:
        print(f"{name:<46} {1e3 * t:10.3f} {1e3 * t0:9.3f} {t / t0:8.1f}")
    t_cmd = rows[-1][1]
    print(f"\n`his-exudyn modes` computes in {1e3 * t_cmd:.1f} ms after import "
          f"({'well under' if t_cmd < 0.1 else 'under' if t_cmd < 1 else 'OVER'} a second)")


if __name__ == "__main__":
    main()
