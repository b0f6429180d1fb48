"""Frequency response of the linearised model to road displacement.

``H(s) = C (sI - A)^-1 (Br + s Brd)`` with ``s = 2 pi i f``: outputs (mechanical DOFs, strut
travels, chamber pressures; see :func:`~his_exudyn.analysis.linearize.output_matrix`) per
metre of road height under each wheel.  The tyre damper makes the road rate an input too,
hence the ``s Brd`` term.  Solved on the scaled state (MPa, l/s) for conditioning.

Road cases combine the wheels: "in_phase" (every wheel +1, excites bounce and hop 1 of the
half-car) and "anti_phase" (left wheels +1, right -1: roll and hop 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import HisError
from .linearize import LinearModel


@dataclass
class FRF:
    """H[f, output, wheel] (complex, output unit per m of road) at frequencies ``freq_hz``."""

    freq_hz: np.ndarray
    H: np.ndarray
    outputs: list[str]
    output_units: list[str]
    wheels: list[str]

    def response(self, output: str, road: str | Sequence[float] = "in_phase") -> np.ndarray:
        """Complex response of ``output`` to a road case name, a wheel name or wheel weights."""
        try:
            i = self.outputs.index(output)
        except ValueError:
            raise HisError(f"unknown FRF output '{output}' (outputs: {', '.join(self.outputs)})") from None
        return self.H[:, i, :] @ self.road_weights(road)

    def road_weights(self, road) -> np.ndarray:
        if not isinstance(road, str):
            w = np.asarray(road, float)
            if w.shape != (len(self.wheels),):
                raise HisError(f"road weights need one value per wheel ({', '.join(self.wheels)})")
            return w
        if road in self.wheels:
            return np.array([1.0 if w == road else 0.0 for w in self.wheels])
        cases = road_cases(self.wheels)
        if road not in cases:
            raise HisError(f"unknown road case '{road}' (cases: {', '.join(list(cases) + self.wheels)})")
        return cases[road]


def road_cases(wheels: Sequence[str]) -> dict[str, np.ndarray]:
    """Named wheel weightings: in-phase always; anti-phase when wheels are named left/right."""
    cases = {"in_phase": np.ones(len(wheels))}
    left = np.array(["left" in w for w in wheels])
    right = np.array(["right" in w for w in wheels])
    if left.any() and right.any():
        cases["anti_phase"] = np.where(left, 1.0, np.where(right, -1.0, 0.0))
    return cases


def default_frequencies(n: int = 800) -> np.ndarray:
    """0.1 - 50 Hz, logarithmic: body modes near 1 - 3 Hz, wheel hop near 11 Hz."""
    return np.logspace(-1.0, np.log10(50.0), n)


def frf(model: LinearModel, freq_hz: Sequence[float] | None = None,
        outputs: Sequence[str] | None = None) -> FRF:
    """Frequency response of ``outputs`` (default: all) to road displacement per wheel."""
    f = default_frequencies() if freq_hz is None else np.asarray(freq_hz, float)
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise HisError("FRF frequencies must be finite and non-negative [Hz]")
    As, Brs, Brds, Cs = model.scaled()
    names = list(model.outputs) if outputs is None else list(outputs)
    rows = [model.output_index(o) for o in names]
    Cs = Cs[rows]
    s = 2j * np.pi * f
    n = As.shape[0]
    # one batched solve over all frequencies: (s_k I - A) X_k = Br + s_k Brd
    Msys = s[:, None, None] * np.eye(n)[None] - As[None]
    rhs = Brs[None] + s[:, None, None] * Brds[None]
    try:
        X = np.linalg.solve(Msys, rhs)
    except np.linalg.LinAlgError:
        raise HisError("the FRF is singular at a requested frequency (a pole on the imaginary "
                       "axis, e.g. f = 0 with a conserved oil content): leave that frequency out") from None
    H = np.einsum("ij,fjk->fik", Cs, X)
    units = [model.output_units[i] for i in rows]
    return FRF(f, H, names, units, list(model.wheels))


def plot_frf(result: FRF, path: str | Path | None = None, modes=None, title: str | None = None):
    """Magnitude plots: mechanical DOFs, strut travels, chamber pressures, for each road case.

    modes: a :class:`ModalResult` whose multibody undamped frequencies are marked.  Returns
    the figure; with ``path`` it is also saved (atomically).
    """
    from ..fileio import save_figure
    if path is not None:   # a figure outside pyplot: no backend or global state touched
        from matplotlib.figure import Figure
        new_figure = Figure
    else:
        import matplotlib.pyplot as plt
        new_figure = plt.figure

    groups = [("mechanical DOFs", [o for o, u in zip(result.outputs, result.output_units)
                                    if not o.startswith(("z_", "p_"))]),
              ("strut travel", [o for o in result.outputs if o.startswith("z_")]),
              ("chamber pressure", [o for o in result.outputs if o.startswith("p_")])]
    groups = [(g, outs) for g, outs in groups if outs]
    cases = road_cases(result.wheels)
    fig = new_figure(figsize=(8, 3.0 * len(groups)))
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)
    styles = ["-", "--", ":", "-."]
    for ax, (group, outs) in zip(axes[:, 0], groups):
        curves = []
        for j, o in enumerate(outs):
            unit = result.output_units[result.outputs.index(o)]
            scale, shown = (1e-6, "MPa") if unit == "Pa" else (1.0, unit)
            for c, (case, w) in enumerate(cases.items()):
                mag = np.abs(result.H[:, result.outputs.index(o), :] @ w) * scale
                curves.append((mag, styles[c % len(styles)], f"C{j}",
                               f"{o} [{shown}/m], {case.replace('_', '-')}"))
        top = max(c[0].max() for c in curves)
        for mag, style, color, label in curves:
            # responses that vanish by symmetry are round-off (1e-15): leave them out
            if mag.max() > 1e-9 * top:
                ax.loglog(result.freq_hz, mag, style, color=color, label=label)
        ax.set_ylabel(f"|{group}| per m of road")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        if modes is not None:
            for m in modes.modes:
                ax.axvline(m.f_n_hz, color="grey", lw=0.6, alpha=0.6)
                if ax is axes[0, 0] and m.name:
                    ax.annotate(m.name, (m.f_n_hz, 1.0), xycoords=("data", "axes fraction"),
                                fontsize=7, rotation=90, va="top", ha="right", color="grey")
    axes[-1, 0].set_xlabel("frequency [Hz]")
    fig.suptitle(title or "Frequency response to road displacement (linearised model)")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig
