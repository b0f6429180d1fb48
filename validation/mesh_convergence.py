"""Mesh convergence of the lumped pipe model against the transfer matrix method.

For ``pipes.elements_per_pipe`` = 1, 2, 4, 8, 16 the lumped eigenvalues of the default half-car
(:func:`his_exudyn.analysis.modes.compute_modes`) are compared with the distributed-parameter
result (:func:`his_exudyn.analysis.tmm.tmm_modes`, no pipe mesh) for the four multibody modes
and the pipe modes below 300 Hz.  The difference is ``|lambda_n - lambda_tmm| / |lambda_tmm|``;
each lumped eigenvalue is the one nearest to the transfer-matrix root.  Prints Markdown tables,
writes them to ``OUT/mesh_convergence.md`` and a plot to ``OUT/mesh_convergence.png``.

    python validation/mesh_convergence.py [--out out/validation] [--params FILE] [--set k=v]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from his_exudyn import params as P
from his_exudyn.analysis.modes import compute_modes
from his_exudyn.analysis.tmm import tmm_modes
from his_exudyn.vehicles import HalfCarRollPlane

ELEMENTS = (1, 2, 4, 8, 16)
# the paper's free-vibration column (its reference [8], transfer matrix method)
TABLE1 = {"bounce": -2.875 + 6.598j, "roll": -6.568 + 14.987j,
          "hop1": -30.61 + 60.54j, "hop2": -62.62 + 25.52j}


def _fmt(l: complex, digits: int = 3) -> str:
    return f"{l.real:.{digits}f} {'+' if l.imag >= 0 else '-'} {abs(l.imag):.{digits}f}i"


def _pct(x: float) -> str:
    return f"{100 * x:.2g} %"


def study(params: P.Params, elements=ELEMENTS):
    """(rows, timing): one row per mode with the tmm root, lumped roots and differences."""
    t0 = time.perf_counter()
    reference = tmm_modes(HalfCarRollPlane(params))
    t_tmm = time.perf_counter() - t0
    targets = [(m.name, m.eigenvalue) for m in reference.modes]
    targets += [(f"pipe {k + 1} ({m.f_n_hz:.0f} Hz)", m.eigenvalue)
                for k, m in enumerate(reference.fluid_modes)]
    lumped = {}
    for n in elements:
        lam = compute_modes(HalfCarRollPlane(params.replace({"pipes.elements_per_pipe": n}))).eigenvalues
        lumped[n] = lam[lam.imag > 0]
    # one lumped eigenvalue per root (unique assignment of least total relative distance: at
    # n = 1 the two circuits' pipe modes are both nearer the same lumped root)
    from scipy.optimize import linear_sum_assignment
    tmm = np.array([l for _, l in targets])
    values = {}
    for n in elements:
        cost = abs(lumped[n][None, :] - tmm[:, None]) / abs(tmm)[:, None]
        i, j = linear_sum_assignment(cost)
        values[n] = dict(zip(i, lumped[n][j]))
    rows = []
    for k, (name, l_tmm) in enumerate(targets):
        value = {n: complex(values[n][k]) for n in elements}
        rel = {n: abs(v - l_tmm) / abs(l_tmm) for n, v in value.items()}
        row = {"mode": name, "tmm": l_tmm, "lumped": value, "rel": rel}
        if name in TABLE1:
            row["table1"] = abs(l_tmm - TABLE1[name]) / abs(TABLE1[name])
        rows.append(row)
    return rows, reference, t_tmm


def markdown(rows, elements=ELEMENTS) -> str:
    head = "| mode | transfer matrix [1/s] | " + " | ".join(f"n = {n}" for n in elements)
    lines = ["Relative difference of the lumped eigenvalue (n elements per pipe) from the "
             "transfer-matrix root, |lambda_n - lambda_tmm| / |lambda_tmm|; last column: the "
             "transfer-matrix root against Table 1's free-vibration column.", "",
             head + " | order 8->16 | tmm vs Table 1 |",
             "|---|---|" + "---|" * len(elements) + "---|---|"]
    for r in rows:
        e8, e16 = r["rel"].get(8), r["rel"].get(16)
        order = f"{math.log2(e8 / e16):.2f}" if e8 and e16 and e16 > 1e-12 else ""
        t1 = _pct(r["table1"]) if "table1" in r else ""
        lines.append(f"| {r['mode']} | {_fmt(r['tmm'])} | "
                     + " | ".join(_pct(r["rel"][n]) for n in elements) + f" | {order} | {t1} |")
    lines += ["", "Lumped eigenvalues [1/s]:", "",
              "| mode | " + " | ".join(f"n = {n}" for n in elements) + " |",
              "|---|" + "---|" * len(elements)]
    for r in rows:
        lines.append(f"| {r['mode']} | " + " | ".join(_fmt(r["lumped"][n]) for n in elements) + " |")
    return "\n".join(lines)


def plot(rows, path: Path, elements=ELEMENTS):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    n = np.array(elements, float)
    for r in rows:
        style = "o-" if not r["mode"].startswith("pipe") else "s--"
        ax.loglog(n, [max(r["rel"][k], 1e-12) for k in elements], style, label=r["mode"])
    top = max(r["rel"][elements[0]] for r in rows)
    ax.loglog(n, 3 * top * (n / n[0]) ** -2, "k:", label="slope -2")
    ax.set_xlabel("lumped elements per pipe")
    ax.set_ylabel("|lambda_n - lambda_tmm| / |lambda_tmm|")
    ax.set_title("Lumped pipe mesh against the transfer matrix method")
    ax.set_xticks(n, [str(k) for k in elements])
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/validation", help="output directory")
    ap.add_argument("--params", default=None, help="parameter file (default: the paper's half-car)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="parameter override, e.g. fluid.density=900")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    params = P.load(args.params, args.set)
    rows, reference, t_tmm = study(params)
    text = markdown(rows)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "mesh_convergence.md").write_text(text + "\n", encoding="utf-8")
    plot(rows, out / "mesh_convergence.png")
    print(text)
    print(f"\ntransfer matrix method: {reference.info['roots_found']} roots in the region "
          f"(argument principle: {reference.info['roots_counted']}), {t_tmm:.2f} s; "
          f"total {time.perf_counter() - t0:.1f} s; wrote {out / 'mesh_convergence.md'}, "
          f"{out / 'mesh_convergence.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
