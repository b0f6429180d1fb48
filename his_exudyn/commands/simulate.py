"""``his-exudyn simulate``: a transient run from static equilibrium, written to DIR."""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import ParameterError
from ._common import add_params_arguments, load_params

#: the console program may skip the interpreter's teardown after ``run`` (see cli._exit_now):
#: response.csv and response.png are written atomically and closed before ``run`` returns
FAST_EXIT = True


def add_arguments(p):
    p.add_argument("--case", choices=["bounce", "roll", "none"], default=None,
                   help="the paper's inputs: bounce (+h both tyres) or roll (+h left, -h right)")
    p.add_argument("--height", type=float, default=0.05, metavar="H",
                   help="road input height h [m] (default 0.05)")
    p.add_argument("--input", choices=["step", "half-sine", "ramp"], default="step",
                   help="shape of the case input: smoothed step (default), half-sine bump, ramp")
    p.add_argument("--duration", type=float, default=0.1, metavar="S",
                   help="duration [s] of a half-sine bump or ramp (default 0.1)")
    p.add_argument("--profile", metavar="CSV", default=None,
                   help="tabulated road instead of --case: CSV with columns t,left,right (s, m)")
    p.add_argument("--t-end", type=float, default=None, metavar="T", help="simulated time [s]")
    add_params_arguments(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--no-plot", action="store_true", help="skip response.png")
    p.add_argument("--quiet", action="store_true", help="no progress line")


def _road(args, params):
    from .. import road as R
    if args.profile:
        if args.case:
            raise ParameterError("give either --case or --profile, not both")
        return R.read_profile_csv(args.profile), "profile"
    case = args.case or "bounce"
    h = args.height
    if not math.isfinite(h):
        raise ParameterError(f"--height = {h!r} m must be a finite number")
    if args.input == "step":
        return R.case_inputs(case, h, params["road"]["rise_time"]), case
    sign = {"bounce": (1, 1), "roll": (1, -1), "none": (0, 0)}[case]
    cls = R.HalfSineBump if args.input == "half-sine" else R.Ramp
    return {w: cls(s * h, args.duration) for w, s in zip(("left", "right"), sign)}, case


def run(args) -> int:
    from ..simulate import simulate
    params = load_params(args)
    road, case = _road(args, params)
    resp = simulate(params, road, args.t_end, progress=False if args.quiet else None,
                    label=f"{case} {args.height:g} m" if case != "profile" else "profile")
    from ..fileio import ResultSet
    out = Path(args.out)
    # one transaction: the old run's files go, this run's appear, the manifest comes last
    info = {"command": "simulate", "case": case, "height_m": args.height,
            "t_end_s": float(resp.t[-1]), "params": params.source, "overrides": list(args.overrides)}
    with ResultSet(out, expected=["response.csv", "response.png"], info=info) as rs:
        resp.to_csv(rs.path("response.csv"))
        if not args.no_plot:
            from ..report.plots import plot_response
            plot_response(resp, rs.path("response.png"),
                          f"{case} input, h = {args.height:g} m" if case != "profile" else args.profile)
    print(summary(resp, out, plotted=not args.no_plot))
    return 0


def summary(resp, out: Path, plotted: bool = True) -> str:
    lines = [f"simulated {resp.t[-1]:g} s in {resp.info['compute_time_s']:.2f} s of compute "
             f"({resp.info['steps']} steps, {resp.info['newton_iterations']} Newton iterations)"]
    lines.append(f"{'channel':8s} {'peak':>12s} {'final':>12s}  unit")
    for name in ("y_wl", "y_wr", "y_v", "theta"):
        x = resp[name]
        lines.append(f"{name:8s} {resp.peaks([name])[name]:12.5g} {x[-1]:12.5g}  {resp.units[name]}")
    for name in resp.names:
        if name.startswith("p_") and name.endswith(".accumulator"):
            x = resp[name] / 1e6
            lines.append(f"{name[2:]:24s} pressure {x.min():.3f} .. {x.max():.3f} MPa")
    for w in resp.info.get("warnings", []):
        lines.append(f"warning: {w}")
    lines.append(f"wrote {out / 'response.csv'}" + (f" and {out / 'response.png'}" if plotted else ""))
    return "\n".join(lines)
