"""Shared machinery of the time-domain methods: channel checks and scaling, the matrix of
time-shifted responses, its SVD, the default order and the modal least-squares fit.

For one free decay ``y_k = C A^k x_0 + y_inf`` the matrix whose column ``j`` stacks
``z_j, z_{j+1}, ..., z_{j+r-1}`` is both the SVM's matrix of time-shifted state vectors and
ERA's block Hankel matrix; the methods differ in what they do with it (svm.py, era.py).

The constant ``y_inf`` (step-bump responses settle at a NEW static equilibrium) is removed
exactly by centring the rows of the shifted and the unshifted matrices over the columns:
``H P = O X P`` and ``H1 P = O A X P`` with ``P = I - 11^T/s``, so the shift relation holds
without the offset and without any estimate of the final value.  This is the same as fitting
``x_{k+1} = Phi x_k + c`` by least squares with an intercept ``c``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DataError, HisError

NOISE_MARGIN = 1.25  # a singular value counts as signal when it is 25 % above the noise edge
SIGNAL_RTOL = 1e-10  # ... and above this fraction of the largest (round-off floor)
MAX_ORDER = 40  # default cap of the automatic order and of the stabilisation diagram
MAX_COLUMNS = 6000  # longer records use evenly spaced columns (shift relation unaffected)
NEGLIGIBLE = 1e-10  # a channel whose RMS is below this fraction of the largest is noise


@dataclass
class Prepared:
    """Validated, windowed, scaled data of one identification.

    ``z`` holds the displacement channels (first ``m`` columns) then any velocity channels,
    each divided by ``scale`` (its RMS about the mean, in its own unit).
    """

    names: tuple[str, ...]
    velocity_names: tuple[str, ...]
    z: np.ndarray
    scale: np.ndarray
    mean: np.ndarray
    dt: float
    window: tuple[float, float]
    source: str
    dropped: tuple[str, ...]

    @property
    def m(self) -> int:
        return len(self.names)

    @property
    def q(self) -> int:
        return self.z.shape[1]


def prepare(record, channels=None, velocities=None, negligible=NEGLIGIBLE,
            drop_constant=False) -> Prepared:
    """Select channels, reject (or drop) those without information, scale to unit RMS."""
    velocities = tuple(_names(velocities, "velocities"))
    if channels is None:
        channels = [c for c in record.names if c not in velocities]
    channels = tuple(_names(channels, "channels"))
    for c in velocities:
        if c in channels:
            raise HisError(f"channel '{c}' is given both as a displacement and a velocity")
    rec = record.select(list(channels) + list(velocities))
    src = rec.source
    dropped = []
    keep_d, keep_v = [], []
    for group, keep in ((channels, keep_d), (velocities, keep_v)):
        if not group:
            continue
        cols = np.column_stack([rec.column(c) for c in group])
        std = cols.std(axis=0)
        level = np.abs(cols).max(axis=0)
        big = int(np.argmax(std))
        for j, c in enumerate(group):
            if np.ptp(cols[:, j]) == 0 or std[j] <= 1e-12 * level[j]:
                msg = (f"{src}: channel '{c}' is constant over the window; it carries no "
                       "information, leave it out (channels= / --channels)")
            elif negligible and std[j] < negligible * std[big]:
                msg = (f"{src}: channel '{c}' varies by only {std[j]:.3g} RMS, under "
                       f"{negligible:g} of channel '{group[big]}' ({std[big]:.3g}); it carries "
                       "no information, leave it out (channels= / --channels)")
            else:
                keep.append(c)
                continue
            if not drop_constant:
                raise DataError(msg)
            dropped.append(c)
    if not keep_d:
        raise DataError(f"{src}: no displacement channel with information is left")
    rec = rec.select(keep_d + keep_v)
    data = rec.data
    scale = data.std(axis=0)
    # unit RMS about the mean: channels in m, rad or Pa weigh alike in the SVD and the fit
    z = (data - data.mean(axis=0)) / scale
    return Prepared(tuple(keep_d), tuple(keep_v), z, scale, data.mean(axis=0), rec.dt,
                    (float(rec.t[0]), float(rec.t[-1])), src, tuple(dropped))


def _names(value, label):
    if value is None:
        return []
    if isinstance(value, str):
        value = value.split(",")
    try:
        out = [str(v).strip() for v in value]
    except TypeError:
        raise HisError(f"{label} must be a list of channel names, got {value!r}") from None
    return out


def check_order(order) -> int | None:
    if order is None:
        return None
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
        raise HisError(f"order must be a positive integer, got {order!r}")
    if order < 1:
        raise HisError(f"order must be a positive integer, got {order}")
    return int(order)


def min_samples(order: int, q: int) -> int:
    """Samples needed for ``order`` poles from ``q`` channels: rows r*q > order, and at least
    2*(order+1) columns so that the least squares is over-determined."""
    return math.ceil((order + 1) / q) + 2 * order + 2


class Subspace:
    """The shifted/unshifted response matrices of ``prep`` (``rows`` block rows), centred when
    ``offset``, with the SVD of the unshifted one truncated to ``kmax`` directions.

    ``order`` fixes the size; ``order=None`` sizes the matrices for the automatic order (up to
    ``max_order``).  ``rows_target`` is the default number of rows ``r*q``: more rows average
    the noise better (measured: 1 % noise, poles within 0.3 % at 400 rows, 3 % at 160).
    """

    def __init__(self, prep: Prepared, order: int | None, rows: int | None, offset: bool,
                 rows_target: int, max_order: int = MAX_ORDER):
        z, q = prep.z, prep.q
        N = z.shape[0]
        self.prep, self.offset = prep, bool(offset)
        n_req = order if order is not None else 2
        r_need = math.ceil((n_req + 1) / q)
        if rows is None:
            r = max(r_need, min(math.ceil(rows_target / q), N // 3))
        else:
            if isinstance(rows, bool) or not isinstance(rows, (int, np.integer)) or rows < 1:
                raise HisError(f"rows/shifts must be a positive integer, got {rows!r}")
            r = int(rows)
            if r < r_need:
                raise HisError(f"{r} shifted copies of {q} channel(s) give {r * q} rows, order "
                               f"{n_req} needs more than {n_req}")
        s = N - r
        if s < 2 * n_req + 2:
            need = max(min_samples(n_req, q), r + 2 * n_req + 2)
            what = f"for order {order}" if order is not None else "to identify any mode"
            raise DataError(f"{prep.source}: {N} samples in the window, at least {need} needed "
                            f"{what} with {q} channel(s)")
        cols = np.arange(s)
        if s > MAX_COLUMNS:
            cols = np.unique(np.linspace(0, s - 1, MAX_COLUMNS).round().astype(int))
        self.rows = r
        W = np.lib.stride_tricks.sliding_window_view(z, r, axis=0)  # (N-r+1, q, r)
        # column j = [z_j; z_{j+1}; ...; z_{j+r-1}] (block i holds the q channels at j+i)
        self.H0 = W[cols].transpose(0, 2, 1).reshape(cols.size, r * q).T
        self.H1 = W[cols + 1].transpose(0, 2, 1).reshape(cols.size, r * q).T
        if self.offset:
            self.mean0 = self.H0.mean(axis=1, keepdims=True)
            self.mean1 = self.H1.mean(axis=1, keepdims=True)
            H0c, H1c = self.H0 - self.mean0, self.H1 - self.mean1
        else:
            H0c, H1c = self.H0, self.H1
        M, s_eff = H0c.shape
        try:
            U, S, Vt = np.linalg.svd(H0c, full_matrices=False)
        except np.linalg.LinAlgError as exc:
            raise DataError(f"{prep.source}: the SVD of the response matrix failed ({exc})") from None
        self.S = S
        cap = min(M - 1, s_eff // 2 - 1, len(S))
        if order is None:
            self.kmax = max(1, min(max_order, cap))
        else:
            self.kmax = order
        k = self.kmax
        self.U, self.V = U[:, :k], Vt[:k].T
        self.G = self.U.T @ H1c @ self.V  # U^T H1 V: every order's realisation is a block of it
        # reduced (uncentred) states U^T H for the SVM's least squares with an intercept
        self.P0, self.P1 = self.U.T @ self.H0, self.U.T @ self.H1
        self.shape = (M, s_eff)
        self.n_max_possible = cap
        del self.H0, self.H1  # the big matrices are not needed any more

    def default_order(self) -> tuple[int, str]:
        """Number of singular values above the noise: ``NOISE_MARGIN`` times the edge
        ``sigma (sqrt(a) + sqrt(b))`` of an a x b white-noise matrix, with ``sigma`` estimated
        from the energy beyond ``kmax`` directions, and above ``SIGNAL_RTOL`` of the largest."""
        S, k = self.S, self.kmax
        a, b = sorted(self.shape)
        floor = SIGNAL_RTOL * S[0]
        edge = 0.0
        if a - k > 0 and len(S) > k:
            sigma = math.sqrt(float(np.sum(S[k:] ** 2)) / ((a - k) * b))
            edge = sigma * (math.sqrt(a) + math.sqrt(b))
        thresh = max(NOISE_MARGIN * edge, floor)
        n = int(np.sum(S[:k] > thresh))
        if n == 0:
            raise DataError(f"{self.prep.source}: no part of the response stands above the noise "
                            "(all singular values within 25 % of the noise level); give an order")
        note = (f"order {n} chosen: {n} singular value(s) of the response matrix above "
                f"{thresh / S[0]:.2e} of the largest (noise edge x {NOISE_MARGIN:g})")
        if n == k and k < self.n_max_possible:
            note += f"; capped at {k}"
        return n, note


def modal_fit(prep: Prepared, mu: np.ndarray, offset: bool):
    """Least-squares amplitudes of the discrete poles ``mu`` (|mu| < 1) and of a constant.

    Returns (contribution per pole, offset per channel in physical units or None, relative
    RMS residual).  The contribution of a pole is the RMS of its term over the RMS of the
    centred data, both over all channels in scaled units.
    """
    z = prep.z
    N = z.shape[0]
    k = np.arange(N)[:, None]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        basis = np.exp(k * np.log(mu.astype(complex))[None, :]) if mu.size else np.zeros((N, 0))
    if offset:
        basis = np.column_stack([basis, np.ones(N)])
    if basis.shape[1] == 0:
        return np.zeros(0), None, 1.0
    try:
        coef, *_ = np.linalg.lstsq(basis, z.astype(complex), rcond=None)
    except np.linalg.LinAlgError:
        return np.full(mu.size, np.nan), None, float("nan")
    total = float(np.sqrt(np.mean(z ** 2)))
    contrib = np.empty(mu.size)
    for i in range(mu.size):
        term = np.outer(basis[:, i], coef[i])
        # a complex pair's real response is twice the real part of one member's term
        term = 2 * term.real if mu[i].imag != 0 else term.real
        contrib[i] = float(np.sqrt(np.mean(term ** 2))) / total
    fit = (basis @ coef).real
    # pairs are both in the basis: the conjugate halves add up to a real fit
    residual = float(np.sqrt(np.mean((z - fit) ** 2))) / total
    off = None
    if offset:
        off = prep.mean + prep.scale * coef[-1].real  # back to physical units
    return contrib, off, residual
