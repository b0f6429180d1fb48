"""``identify``: record in, :class:`IdentificationResult` out, by the SVM or by ERA."""

from __future__ import annotations

import difflib
import math
from typing import Mapping

import numpy as np

from ..errors import DataError, HisError
from . import era, svm
from ._refine import refine
from ._subspace import MAX_ORDER, NEGLIGIBLE, Prepared, Subspace, check_order, modal_fit, prepare
from .modal import (HEAVY_DAMPING, WEAK_CONTRIBUTION, IdentificationResult, IdentifiedMode,
                    RealPole, SpuriousPole, normalise_to_largest)
from .record import Record

# method -> (realisation, default rows, name of its rows option)
METHODS = {
    "svm": (svm.realize, svm.ROWS_TARGET, "shifts"),
    "era": (era.realize, era.ROWS_TARGET, "rows"),
}
METHOD_TITLES = {"svm": "state variable method", "era": "eigensystem realization algorithm"}
COMMON_OPTIONS = ("channels", "velocities", "offset", "reference_channel", "drop_constant",
                  "negligible", "max_order", "refine", "spacing")
NEAR_NYQUIST = 0.4  # flag modes with fewer than 5 samples per undamped period


def as_record(record) -> Record:
    """A :class:`Record` from a Record, a tuple ``(t, data, names[, units])`` or a mapping of
    Exudyn sensor arrays ``{name: rows [t, values...]}``."""
    if isinstance(record, Record):
        return record
    if isinstance(record, Mapping):
        return Record.from_sensor_arrays(record)
    if isinstance(record, (tuple, list)) and len(record) in (3, 4):
        return Record(*record)
    raise HisError("identify needs a Record, a tuple (t, data, names) or a mapping of sensor "
                   f"arrays, got {type(record).__name__}")


def check_method(method) -> str:
    if method not in METHODS:
        hint = difflib.get_close_matches(str(method), list(METHODS), n=1)
        raise HisError(f"unknown identification method {method!r}"
                       + (f" (did you mean '{hint[0]}'?)" if hint else "")
                       + f"; methods are: {', '.join(METHODS)}")
    return method


def build(record, method, order, t_start, t_end, opts: dict, max_order=MAX_ORDER):
    """Shared front end of :func:`identify` and the stabilisation diagram."""
    method = check_method(method)
    realize_fn, rows_target, rows_key = METHODS[method]
    allowed = COMMON_OPTIONS + (rows_key,)
    for k in opts:
        if k not in allowed:
            hint = difflib.get_close_matches(k, allowed, n=1)
            raise HisError(f"unknown option '{k}' for method '{method}'"
                           + (f" (did you mean '{hint[0]}'?)" if hint else "")
                           + f"; options are: {', '.join(allowed)}")
    order = check_order(order)
    if "max_order" in opts:
        max_order = check_order(opts["max_order"])
    negligible = opts.get("negligible", NEGLIGIBLE)
    if isinstance(negligible, bool) or not isinstance(negligible, (int, float)) \
            or not 0 <= negligible < 1:
        raise HisError(f"negligible must be a number in [0, 1), got {negligible!r}")
    rec = as_record(record)
    if t_start is not None or t_end is not None:
        rec = rec.window(t_start, t_end)
    prep = prepare(rec, opts.get("channels"), opts.get("velocities"), negligible,
                   bool(opts.get("drop_constant", False)))
    ref = opts.get("reference_channel")
    if ref is not None and ref not in prep.names:
        hint = difflib.get_close_matches(str(ref), prep.names, n=1)
        raise HisError(f"reference channel '{ref}' is not among the channels"
                       + (f" (did you mean '{hint[0]}'?)" if hint else "")
                       + f": {', '.join(prep.names)}")
    sub = Subspace(prep, order, opts.get(rows_key), opts.get("offset", True), rows_target,
                   max_order=max_order or MAX_ORDER, spacing=opts.get("spacing"))
    return prep, sub, realize_fn


def identify(record, method: str = "svm", order: int | None = None,
             t_start: float | None = None, t_end: float | None = None,
             **opts) -> IdentificationResult:
    """Identify modes, real poles and shapes from a free-decay record.

    Parameters
    ----------
    record : :class:`Record`, ``(t [s], data (n_samples, n_channels), names)`` or
        ``{name: Exudyn sensor array}``.
    method : ``"svm"`` (state variable method, default) or ``"era"``.
    order : model order = number of poles (a complex pair counts 2).  ``None``: the number of
        singular values of the (centred, unit-RMS) response matrix that stand 40 % above its
        noise floor (the median singular value beyond the ``max_order`` = 40 leading ones) and
        above 1e-7 of the largest, at most ``max_order``; ``result.notes`` states the choice.
    t_start, t_end : window [s] of the free decay (default: the whole record).

    Options: ``channels`` (displacement channels; default all but ``velocities``),
    ``velocities`` (velocity channels, extra state/outputs), ``offset`` (fit the constant of
    the new static equilibrium; default True), ``reference_channel`` (normalise shapes to it;
    default: each shape to its largest coefficient), ``drop_constant`` (drop channels without
    information instead of raising; default False), ``negligible`` (RMS fraction of the
    largest channel below which a channel counts as noise; 1e-10), ``max_order`` (cap of the
    automatic order), ``shifts`` (svm) / ``rows`` (era): number of time-shifted copies,
    ``spacing``: samples between copies (default: chosen from the record, see
    :class:`~._subspace.Subspace`), ``refine`` (default False): refine the poles by nonlinear
    least squares of the modal model (output error, :mod:`._refine`), shapes then from the
    fitted amplitudes.

    Poles that cannot be physical (unstable, negative real discrete pole, beyond the Nyquist
    frequency) are set apart in ``result.spurious`` with the reason, never dropped silently;
    heavily damped modes are kept and flagged.
    """
    prep, sub, realize_fn = build(record, method, order, t_start, t_end, opts)
    notes = []
    if order is None:
        order, note = sub.default_order()
        notes.append(note)
    if prep.dropped:
        notes.append("dropped channels without information: " + ", ".join(prep.dropped))
    offset = bool(opts.get("offset", True))
    try:
        mu, shapes = realize_fn(sub, order)
    except (np.linalg.LinAlgError, ValueError) as exc:  # ValueError: non-finite matrix
        raise DataError(f"{prep.source}: the {METHOD_TITLES[method]} failed numerically "
                        f"({exc})") from None
    spurious = ()
    refined = False
    if opts.get("refine", False):
        entries = classify(mu, prep.dt)
        out = refine(prep, [e[2] for e in entries if e[0] != "spurious"], offset)
        if out is None:
            notes.append("the nonlinear refinement failed; poles are the unrefined estimate")
        else:
            spurious = tuple(SpuriousPole(e[2], e[3], complex(mu[e[1]])) for e in entries
                             if e[0] == "spurious")
            lam, shapes = out
            mu = np.exp(lam * prep.dt)
            refined = True
            notes.append(f"poles refined by nonlinear least squares from the {method} estimate; "
                         "shapes from the fitted amplitudes")
    return assemble(prep, mu, shapes, method, order, offset,
                    opts.get("reference_channel"), tuple(notes),
                    tuple(float(x) for x in sub.S[:max(order, sub.kmax) + 1] / sub.S[0]),
                    spurious, refined)


def continuous_poles(mu: np.ndarray, dt: float) -> np.ndarray:
    """lambda = ln(mu)/dt [1/s] (principal branch: |Im| <= pi/dt)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(mu.astype(complex)) / dt


def classify(mu: np.ndarray, dt: float):
    """Split discrete poles into ("mode"|"real"|"spurious", index, lambda, reason) entries.

    Only the Im > 0 member of a complex pair is returned.
    """
    lam = continuous_poles(mu, dt)
    w_nyq = math.pi / dt
    out = []
    for i, (z, l) in enumerate(zip(mu, lam)):
        real = z.imag == 0  # LAPACK returns real eigenvalues of a real matrix exactly real
        if not real and z.imag < 0:
            continue
        if z == 0:
            out.append(("spurious", i, complex(-np.inf), "zero discrete pole"))
        elif real and z.real < 0:
            out.append(("spurious", i, complex(l), "negative real discrete pole, at the "
                                                    "Nyquist frequency"))
        elif abs(z) >= 1:
            out.append(("spurious", i, complex(l), "unstable (Re >= 0)"))
        elif abs(l) > w_nyq:
            out.append(("spurious", i, complex(l), "beyond the Nyquist frequency"))
        else:
            out.append(("real" if real else "mode", i, complex(l), ""))
    return out


def assemble(prep: Prepared, mu, shapes, method, order, offset, reference_channel, notes,
             singular_values, spurious=(), refined=False) -> IdentificationResult:
    """Classify, fit amplitudes, normalise shapes and sort into an IdentificationResult."""
    entries = classify(mu, prep.dt)
    physical = [e for e in entries if e[0] != "spurious"]
    # both members of each pair enter the amplitude fit (the data are real)
    fit_mu = []
    for kind, i, _, _ in physical:
        fit_mu.append(mu[i])
        if kind == "mode":
            fit_mu.append(np.conj(mu[i]))
    contrib, off, residual = modal_fit(prep, np.array(fit_mu, dtype=complex), offset)
    duration = prep.window[1] - prep.window[0]
    f_nyq = 0.5 / prep.dt
    modes, reals, spurious = [], [], list(spurious)
    pos = 0
    for kind, i, lam, reason in entries:
        if kind == "spurious":
            spurious.append(SpuriousPole(lam, reason, complex(mu[i])))
            continue
        c = float(contrib[pos]) if pos < len(contrib) else None
        pos += 2 if kind == "mode" else 1
        raw = {name: complex(shapes[j, i]) for j, name in enumerate(prep.names)}
        shape = normalise_to_largest(raw)
        flags = []
        if c is not None and c < WEAK_CONTRIBUTION:
            flags.append("weak")
        if kind == "real":
            reals.append(RealPole(lam.real, {k: v.real for k, v in shape.items()},
                                  tuple(flags), c))
            continue
        mode = IdentifiedMode(lam, shape, None, (), c)
        if mode.zeta > HEAVY_DAMPING:
            flags.insert(0, "heavily damped")
        if mode.f_n_hz > NEAR_NYQUIST * f_nyq:
            flags.append("near Nyquist")
        if mode.f_d_hz * duration < 1:
            flags.append("under one cycle in the window")
        mode = IdentifiedMode(lam, shape, None, tuple(flags), c)
        if reference_channel is not None:
            mode = _normalise_or_flag(mode, reference_channel)
        modes.append(mode)
    modes.sort(key=lambda m: m.f_n_hz)
    reals.sort(key=lambda p: abs(p.eigenvalue))  # slowest first
    offset_dict = None if off is None else {n: float(off[j]) for j, n in enumerate(prep.names)}
    return IdentificationResult(tuple(modes), tuple(reals), tuple(spurious), method, int(order),
                                prep.names, prep.dt, prep.window, offset_dict, residual,
                                singular_values, notes, refined)


def _normalise_or_flag(mode: IdentifiedMode, ref: str) -> IdentifiedMode:
    from dataclasses import replace

    try:
        return mode.normalised(ref)
    except HisError:
        return replace(mode, flags=mode.flags + ("reference channel is zero",))
